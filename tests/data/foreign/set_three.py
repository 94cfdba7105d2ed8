"""The third set of foreign models (``author.py`` writes them after ``set_two.py``), built as the
second (its docstring): from what such objects look like, every brick and part placed explicitly."""

from __future__ import annotations

from builder_kit import BLACK, BLUE, BROWN, GREEN, GREY, RED, WHITE, YELLOW, Model, model


@model("Box Van", "truck", "a tall hollow box body of one-thick walls on a long chassis, a separate cab with "
       "an open windscreen between 1x1 pillars, three axles of 1x2 wheels")
def _(m: Model) -> None:
    for x in (0, 5):
        for y in (1, 4, 14):
            m.b("1x2", x, y, 0, 0, BLACK)
    for x in (0, 2, 4):
        for y in (0, 6, 12):
            m.b("2x6", x, y, 1, 0, GREY)
    for y in range(0, 18, 2):
        m.b("2x6", 0, y, 2, 1, GREY)
    for z in range(3, 8):
        off = z % 2
        m.row_x(0, 6, 0, z, WHITE, offset=off)
        m.row_x(0, 6, 11, z, WHITE, offset=off)
        for x in (0, 5):
            m.row_y(x, 1, 11, z, WHITE, offset=1 - off)
    for y in range(0, 12, 2):
        m.b("2x6", 0, y, 8, 1, WHITE)
    for z in (3, 4, 5):
        for x in (0, 5):
            m.row_y(x, 13, 17, z, BLUE)
        m.row_x(1, 5, 13, z, BLUE)
        if z == 4:  # the windscreen, open between two pillars
            m.b("1x1", 0, 17, z, 0, BLUE)
            m.b("1x1", 5, 17, z, 0, BLUE)
        else:
            m.row_x(0, 6, 17, z, BLUE, offset=1 if z == 5 else 0)
    m.b("2x6", 0, 13, 6, 1, BLUE)
    m.b("2x6", 0, 15, 6, 1, BLUE)
    m.b("1x6", 0, 17, 6, 1, BLUE)


@model("Passenger Coach", "train", "a long four-wide coach on two 2x4 bogies: a floor of 2x6s, one-thick "
       "sides with four windows each, end walls and a roof of 2x4s")
def _(m: Model) -> None:
    m.b("2x4", 1, 1, 0, 0, BLACK)
    m.b("2x4", 1, 15, 0, 0, BLACK)
    for x in (0, 2):
        for y in (0, 6, 12):
            m.b("2x6", x, y, 1, 0, GREY)
        m.b("2x2", x, 18, 1, 0, GREY)
    for z in (2, 3, 4):
        for x in (0, 3):
            if z == 3:  # pillars between the windows y 2..3, 6..7, 10..11, 14..15
                for y, t in ((0, "1x2"), (4, "1x2"), (8, "1x2"), (12, "1x2"), (16, "1x4")):
                    m.b(t, x, y, z, 0, GREEN)
            else:
                m.row_y(x, 0, 20, z, GREEN, offset=z == 4)
        m.row_x(1, 3, 0, z, GREEN)
        m.row_x(1, 3, 19, z, GREEN)
    for y in range(0, 20, 2):
        m.b("2x4", 0, y, 5, 1, RED)


@model("Twin Booster Launcher", "rocket", "a 2x2 core with two 1x2 boosters tied by 2x4 straps, booster "
       "nose cones of 45-degree slopes (3040b) and a wedge nose of two double slopes (3044b)")
def _(m: Model) -> None:
    for z in range(16):
        if z in (3, 7):
            m.b("2x4", 1, 2, z, 1, GREY)
            continue
        m.b("2x2", 2, 2, z, 0, WHITE)
        if z < 9:
            m.b("1x2", 1, 2, z, 0, WHITE)
            m.b("1x2", 4, 2, z, 0, WHITE)
    for x in (1, 4):
        m.p("slope1x2", x, 2, 9, 0, RED)
    for x in (2, 3):
        m.p("ridge1x2", x, 2, 16, 0, RED)


@model("Palm Tree", "tree", "a trunk of 1x2 bricks one wide and eleven high on a 2x2 foot, a crown of "
       "four 1x8 fronds in two crossed pairs, a 2x2 top, the frond tips hanging down")
def _(m: Model) -> None:
    m.b("2x2", 3, 3, 0, 0, BROWN)
    m.column("1x2", 3, 3, 1, 12, BROWN)
    for y in (3, 4):
        m.b("1x8", 0, y, 12, 1, GREEN)
    for x in (3, 4):
        m.b("1x8", x, 0, 13, 0, GREEN)
    m.b("2x2", 3, 3, 14, 0, GREEN)
    for x, y, z in ((0, 3, 11), (7, 4, 11), (3, 0, 12), (4, 7, 12)):
        m.b("1x1", x, y, z, 0, GREEN)


@model("Tiled Kitchen Table", "table", "a table on 1x1 legs, an apron of 1x8s and 1x6s crossing at the "
       "corners, a top of 2x4 plates (3020) under 2x2 tiles (3068b)")
def _(m: Model) -> None:
    for x, y in ((0, 0), (7, 0), (0, 5), (7, 5)):
        m.column("1x1", x, y, 0, 5, BROWN)
    for y in (0, 5):
        m.b("1x8", 0, y, 5, 1, BROWN)
    for x in (0, 7):
        m.b("1x6", x, 0, 6, 0, BROWN)
    for x in (0, 4):
        for y in (0, 2, 4):
            m.p("plate2x4", x, y, 7, 0, WHITE)
    for x in range(0, 8, 2):
        for y in (0, 2, 4):
            m.p("tile2x2", x, y, 7, 0, BLUE, lift=8)


@model("Wire Chair", "chair", "a small chair of 1x1 legs, a 4x4 seat of two crossed 1x4 layers, a back of "
       "two 1x1 posts with two 1x4 rails")
def _(m: Model) -> None:
    for x, y in ((0, 0), (3, 0), (0, 3), (3, 3)):
        m.column("1x1", x, y, 0, 4, BLACK)
    for y in range(4):
        m.b("1x4", 0, y, 4, 1, YELLOW)
    for x in range(4):
        m.b("1x4", x, 0, 5, 0, YELLOW)
    for z in (6, 7, 9):
        m.b("1x1", 0, 3, z, 0, BLACK)
        m.b("1x1", 3, 3, z, 0, BLACK)
    m.b("1x4", 0, 3, 8, 1, BLACK)
    m.b("1x4", 0, 3, 10, 1, BLACK)
