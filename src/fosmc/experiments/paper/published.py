"""The paper's published numbers (Ahmed, Azar & Tounsi, Entropy 2022, Section 6)."""

# RMS tracking error of Case 2, rad, joints 1-3.
PAPER_RMS = {"AFoFxNTSM": (0.0124, 0.0125, 0.0123), "ATDENTSM": (0.0317, 0.0189, 0.0294)}
