target_type: 'checkerboard'
targetCols: 6
targetRows: 7
rowSpacingMeters: 0
colSpacingMeters: 0.06
