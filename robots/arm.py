"""The one interface of a kinematic family, as :class:`~robots.model.Robot` uses it.

Each family (the closed forms of :mod:`robots.families`, the numerical URDF arm of
:mod:`robots.urdf`) subclasses :class:`ArmKinematics`; arrays in, arrays out, SI units (m, rad).
"""

from __future__ import annotations

import numpy as np

from robots.chain import ChainJoint


class ArmKinematics:
    """What a kinematic family provides for the arm part (no mount, tool or rail).

    A family subclasses it and implements every method but :meth:`ik_flange`, whose arguments are
    declared here once: the family's solve is :meth:`_ik`.
    """

    #: Number of arm joints.
    arm_dof: int
    #: Number of IK branches returned by :meth:`ik_flange` (fixed order).
    n_branches: int
    #: ``"arm_angle"`` when the family itself is redundant (SRS), else ``None``.
    internal_redundancy: str | None
    #: ``(a, m, b, sign)``: at ``sin q_m = 0`` the pose fixes only ``q_a + sign cos(q_m) q_b``;
    #: the IK moves that split within the joint limits (``robots.srs_core.split_within_limits``).
    singular_splits: tuple = ()
    #: The value (rad) at which the IK holds the last arm joint, or None (the joint is solved):
    #: a wrapper whose IK is :meth:`unpinned`'s with that joint then set to this value
    #: (``planner.redundancy.spin``), which the compiled kernels reproduce (``robots.ik_compiled``).
    pinned_last: float | None = None

    def unpinned(self) -> ArmKinematics:
        """The family arm whose closed form this arm's IK runs (itself unless pinned)."""
        return self

    def fk_flange(self, q: np.ndarray) -> np.ndarray:
        """Base <- flange (..., 4, 4) of arm joints (..., arm_dof)."""
        raise NotImplementedError

    def ik_flange(
        self,
        T: np.ndarray,
        psi: np.ndarray | None,
        branch: int | None = None,
        *,
        check: bool = True,
    ) -> np.ndarray:
        """All branches (..., n_branches, arm_dof), NaN rows where a branch does not exist; with
        ``branch``, that row only (..., arm_dof).  ``check=False``: ``T`` is known to be a valid
        transform (built by :class:`Robot` from validated ones), skip validating it again."""
        return self._ik(T, psi, branch, check)

    def _ik(
        self, T: np.ndarray, psi: np.ndarray | None, branch: int | None, check: bool
    ) -> np.ndarray:
        """The family's inverse kinematics behind :meth:`ik_flange` (the same arguments)."""
        raise NotImplementedError

    def branch_of(self, q: np.ndarray) -> np.ndarray:
        """Branch index (...) of arm configurations."""
        raise NotImplementedError

    def arm_angle(self, q: np.ndarray) -> np.ndarray:
        """Internal redundancy value (...) of arm configurations (SRS only)."""
        raise NotImplementedError

    def chain_joints(self) -> tuple[list[ChainJoint], np.ndarray]:
        """Arm joints (first placement relative to the DH base) and the flange placement."""
        raise NotImplementedError

    def indicator_parts(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Family-specific indicators (each (...) in [0, 1]) of arm configurations, by the name of
        their class in ``robots.indicators.INDICATORS`` (J2, J3, J4)."""
        raise NotImplementedError
