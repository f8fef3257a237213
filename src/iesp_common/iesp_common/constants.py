"""Physical constants used by every core (one place for each)."""

#: standard gravity, m/s^2 (CGPM 1901; ISO 80000-3)
G = 9.80665
