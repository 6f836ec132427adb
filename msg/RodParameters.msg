# Material and geometry of an isotropic rod with circular cross-section (SI units).
float64 youngs_modulus   # E [Pa]
float64 poisson_ratio    # nu [-]
float64 diameter         # d [m]
float64 length           # L [m]
