"""Surrogate calibration: training sets (dataset), NN ensemble (nn) and RF (rf) surrogates, dense
grids (grid), the failure classifier (failures), candidates likely to validate (candidates),
validated settings from the config schema (settings) and the stage functions behind the CLI
(stages); `models.load_surrogate` loads either saved model. The replicate validation of the
candidates is method-neutral: `demcal.validation`."""
