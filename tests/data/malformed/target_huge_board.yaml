target_type: 'checkerboard'
targetCols: 100000
targetRows: 7
rowSpacingMeters: 0.06
colSpacingMeters: 0.06
