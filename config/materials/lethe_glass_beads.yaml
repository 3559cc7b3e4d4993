# Glass beads of Lethe's rotating-drum calibration example: public repository
# chaos-polymtl/lethe, examples/dem/3d-rotating-drum-calibration (rotating-drum.prm, README.md).
# Only a drum was measured, so the heap workflow does not take this file (it stops with a
# one-line error naming measured_aor); studies/lethe_calibration.py calibrates it on the drum
# (docs/drum_test.md, "Against a published drum calibration").
name: lethe_glass_beads
description: >
  Monodisperse glass beads of 5.95 mm in a drum of 138 mm diameter and 185 mm length turning at
  2.198 rad/s (6,000 beads), Lethe's example; its parametric sweep found e 0.9, mu_s 0.3,
  mu_r 0.02, the same for the walls.
density: 1768              # kg/m^3 (rotating-drum.prm)
collision_time: 1.0e-3     # s; used by the linear law only (the hertz law's step follows Y)
contact_law: hertz         # Lethe's Hertz-Mindlin
youngs_modulus: 2.4e+6     # Pa (rotating-drum.prm)
poisson_ratio: 0.37
psd:                       # monodisperse: a log-normal of geometric std 1.001
  kind: lognormal
  median_um: 5950
  geometric_std: 1.001
  basis: number
measurements:
  drum_aor:
    value: 26.0            # deg, Lethe's README ("the experimental results indicate 26 degrees")
    uncertainty: 1.0       # deg: assumed; the README gives no scatter
priors:
  bond_number: {value: 0.0}  # dry glass beads, no adhesion
# No wall_friction: as in Lethe, every wall takes the combination's own mu_s and mu_r.
calibration_attempts:
  default: {restitution: [0.5, 0.95], sliding_friction: [0.02, 0.6], rolling_friction: [0.0, 0.1], bond_number: [0.0, 0.1]}
surrogate_ranges: {restitution: [0.5, 0.95], sliding_friction: [0.02, 0.6], rolling_friction: [0.0, 0.1], bond_number: [0.0, 0.1]}
