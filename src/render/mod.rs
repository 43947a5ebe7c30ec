//! Raster pictures: a small RGB canvas, lines, rectangles, a bitmap font, colour maps, PNG.
