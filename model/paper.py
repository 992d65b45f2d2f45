"""The published values of Bonamy & Mills' Fig. 2, behind its theory curves.

Fig. 2a fits Eq. 14 with p = 32.6 and the measured angle of repose
Phi_M = 27.5 deg; Fig. 2b fits Eq. 16 to the profiles of a drum of radius
H = 75 d with gamma0 = 0.63 sqrt(g/d) and lambda = 3.62 d, R from Eq. 17.
"""

PAPER = {"p": 32.6, "gamma0": 0.63, "lam": 3.62, "H": 75.0, "phi_M_deg": 27.5}
"""The published values behind the theory curves of Fig. 2 (Eqs. 14, 16 and 17)."""

PAPER_OMEGAS = (0.0005, 0.001, 0.002, 0.003, 0.004)
"""Rotation rates (sqrt(g/d)) to redraw Fig. 2 at: the paper does not list those of
its profiles; these span its small-Omega range, theta from Phi_M to about 35 degrees."""
