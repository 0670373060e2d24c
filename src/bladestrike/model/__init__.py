"""The model: a beam on a rotating hub, its modes and modal integrals, its eigen-solution at
a speed, the impact models and the hub's speed profiles. Validated, frozen objects built
once per beam, per speed or per scene; numerics in :mod:`bladestrike.kernels`.

    beam            Beam: the uniform cantilever (the paper's Table 1 by default)
    blade           Blade: span-varying properties; ElastoDyn, CSV and array readers;
                    the section properties each spanwise output needs
    modes           cantilever roots, the stable eigenfunction form and its table
    quadrature      modal integrals, once per (beam, n) (a blade: and direction), cached
    rotating        the eigen-solution at a hub speed: frequencies, M-orthonormal modes
    stretch         the axial stretch of the tip under the centrifugal load
    impact          ImpactModel and Recontact: the validated choice of an impact model
    speed_profiles  hub speed profiles omega(t) (spin-up, ramp, table) and their checks
"""
