"""What a robot is: descriptions, closed-form and numerical kinematics, indicators.

>>> import robots
>>> robot = robots.load("suspended7")
>>> robot.dof
7
"""

from robots.loader import bundled_names, load
from robots.model import Robot

__all__ = ["Robot", "bundled_names", "load"]
