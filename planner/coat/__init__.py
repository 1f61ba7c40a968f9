"""Coat prediction: the film a plan lays on the part, before painting it.

In: a sampled TCP trajectory with its gun-on intervals (:class:`SprayTrajectory`, from a plan or
a simulated tracking run via ``robot.fk``), a surface (:class:`Surface`: a triangle mesh or a
flat panel) and a gun (:class:`GunParameters`: flow, solids fraction, transfer efficiency,
reference standoff and a deposition model of :mod:`planner.coat.models`).
Out: the dry film thickness at every vertex (:func:`predict`, m) and its statistics
(:func:`coat_statistics`: mean, spread, share inside a target band, worst spots, probes).
Also: :func:`fit_stripe` (calibrate a gun from a measured stripe) and :func:`optimal_pitch`
(the raster pitch for a uniform film).  SI inside; mm and um only at the edges (``planner.io``).
"""

from __future__ import annotations

from planner.coat.calibrate import Stripe, fit_stripe, stripe_profile
from planner.coat.deposit import CoatResult, DepositOptions, predict
from planner.coat.gun import GunParameters
from planner.coat.models import MODELS, DepositionModel, DoubleBeta, Gaussian
from planner.coat.pitch import optimal_pitch, raster_cv
from planner.coat.statistics import coat_statistics, probe_thickness
from planner.coat.surface import Surface
from planner.coat.trajectory import SprayTrajectory, straight_stroke

__all__ = [
    "CoatResult",
    "DepositOptions",
    "DepositionModel",
    "DoubleBeta",
    "Gaussian",
    "GunParameters",
    "MODELS",
    "SprayTrajectory",
    "Stripe",
    "Surface",
    "coat_statistics",
    "fit_stripe",
    "optimal_pitch",
    "predict",
    "probe_thickness",
    "raster_cv",
    "straight_stroke",
    "stripe_profile",
]
