"""rehab-dashboard: iterative learning impedance control of an upper-limb rehabilitation robot."""

from __future__ import annotations

__version__ = "0.1.0"
