"""Surrogate calibration: training sets (dataset), NN (nn) and RF (rf) surrogates, dense grids
(grid), distinct candidates (candidates), failure classifier (failures), validation tables
(validation); `models.load_surrogate` loads either saved model as one predict function."""
