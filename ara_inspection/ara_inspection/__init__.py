"""ARA visual inspection: corrosion segmentation of steel-surface images."""
