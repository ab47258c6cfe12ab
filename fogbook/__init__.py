"""fogbook: a runnable companion to *Fiber-Optic Gyro Inertial Navigation Technology*
(Wang Lidong & Wang Pin, National Defense Industry Press, 2019).

Conventions used throughout the package
---------------------------------------
* SI units inside (rad, s, m, m/s, m/s^2); convert at the edges with :mod:`fogbook.units`.
* Navigation frame n = East-North-Up; body frame b = Right-Forward-Up; Earth frame e;
  inertial frame i.
* Quaternions are scalar-first ``[q0, q1, q2, q3]`` with the Hamilton product.
  A DCM is named after what it maps: ``C_bn`` maps body vectors to navigation vectors.
* Every random function takes ``rng`` (a seed or a ``numpy.random.Generator``).

Heavy optional libraries (scipy.signal, control, filterpy, matplotlib) are imported
only by the modules that need them, so ``import fogbook`` stays fast.
"""
from ._random import rng
from . import units, validate

__version__ = "0.2.0"
__all__ = ["rng", "units", "validate", "__version__"]
