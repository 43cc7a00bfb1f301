"""The image frame every drawing is made in (the paper's picture): IMAGE_SIZE x IMAGE_SIZE pixels,
x right, y down, and the shape frame the shape language draws in (x right, y up, a shape's larger
half-size 1), with the mappings between them. The LLM's boxes, the built-in drawings, the box
pictures and the image -> world placement (geometry.image_to_world) all use this one frame."""
import numpy as np

IMAGE_SIZE = 512
IMAGE_CENTRE = IMAGE_SIZE / 2.0
NOMINAL_RADIUS = 200.0     # a drawing's larger half-size in the image: shapes span about 56..456 px
BOX_PX = 20                # the paper's boxes: one black BOX_PX x BOX_PX square per point


def bounds(strokes):
    """(lowest x and y, highest x and y) over all the strokes' points."""
    pts = np.concatenate(strokes)
    return pts.min(axis=0), pts.max(axis=0)


def normalized(strokes, half=1.0):
    """The strokes centred on the origin, their larger half-extent `half` (a dot stays a dot): how
    a drawing is fitted into a frame (a glyph into the image, a part into its place, a pattern into
    its picture)."""
    lo, hi = bounds(strokes)
    centre, extent = (lo + hi) / 2.0, float((hi - lo).max()) / 2.0
    scale = half / extent if extent > 0 else 1.0
    return [(s - centre) * scale for s in strokes]


def shape_to_image(strokes):
    """Shape-frame strokes (y up, half-size 1) -> the image (y down, half-size NOMINAL_RADIUS)."""
    return [np.column_stack((IMAGE_CENTRE + NOMINAL_RADIUS * s[:, 0], IMAGE_CENTRE - NOMINAL_RADIUS * s[:, 1]))
            for s in strokes]


def image_to_shape(strokes):
    """Image strokes (y down, half-size NOMINAL_RADIUS) -> the shape frame (y up, half-size 1)."""
    return [np.column_stack(((s[:, 0] - IMAGE_CENTRE) / NOMINAL_RADIUS, (IMAGE_CENTRE - s[:, 1]) / NOMINAL_RADIUS))
            for s in strokes]
