"""The numpy-only core: poses, grids, polygons, rasterization, fusion, metrics, borders. No I/O, no clock."""
