"""The second set of foreign models (``author.py`` writes them after ``set_one.py``): built from
what such objects look like, in other proportions and part shapes than the first set -- thin
walls and 1x1 posts, long and tall shapes, and seven with plates, tiles and slopes (LDraw parts
beyond the catalogue bricks, ``builder_kit.OTHER``). Every brick and part is placed explicitly;
``fill`` lays a rectangle of one layer in two-wide bricks, as one covers a floor."""

from __future__ import annotations

from builder_kit import BLACK, BLUE, BROWN, GREEN, GREY, RED, SIZE, TAN, WHITE, YELLOW, Model, model

WIDE = {6: "2x6", 4: "2x4", 2: "2x2", 1: "1x2"}
NARROW = {6: "1x6", 4: "1x4", 2: "1x2", 1: "1x1"}


def fill(m: Model, x0: int, x1: int, y0: int, y1: int, z: int, colour: int, along_x: bool) -> None:
    """Layer ``z`` over [x0, x1) x [y0, y1) in two-wide runs along x (``along_x``) or y, each run
    of 2x6, 2x4 and 2x2 bricks (a one-wide run or a last cell: the one-wide brick)."""
    a0, a1, b0, b1 = (x0, x1, y0, y1) if along_x else (y0, y1, x0, x1)
    for b in range(b0, b1, 2):
        w = min(2, b1 - b)
        a = a0
        while a < a1:
            n = next(k for k in (6, 4, 2, 1) if k <= a1 - a)
            t = (WIDE if w == 2 else NARROW)[n]
            long_along_run = SIZE[t][1] == n and SIZE[t][0] != SIZE[t][1]
            across = SIZE[t][0] != SIZE[t][1] and not long_along_run
            ori = (1 if along_x else 0) if long_along_run else (0 if along_x else 1) if across else 0
            if along_x:
                m.b(t, a, b, z, ori, colour)
            else:
                m.b(t, b, a, z, ori, colour)
            a += n


@model("Doric Temple", "temple", "a two-step platform, eight 1x1 columns, a doubled architrave, cross beams, "
       "a roof of 45-degree slopes (3037, 3039) and a ridge of double slopes (3044b)")
def _(m: Model) -> None:
    fill(m, 0, 12, 0, 8, 0, GREY, along_x=True)
    fill(m, 0, 12, 0, 8, 1, GREY, along_x=False)
    for x in (1, 4, 7, 10):
        for y in (1, 6):
            m.column("1x1", x, y, 2, 8, WHITE)
    for y in (1, 6):
        m.row_x(1, 11, y, 8, WHITE)
        m.row_x(1, 11, y, 9, WHITE, offset=1)
    for x in (1, 4, 7, 10):
        m.b("1x6", x, 1, 10, 0, WHITE)
    m.row_x(1, 11, 3, 11, RED)
    m.row_x(1, 11, 4, 11, RED, offset=1)
    for turn, y in ((0, 1), (2, 5)):  # falling towards the long sides
        m.p("slope4x2", 1, y, 11, turn, RED)
        m.p("slope4x2", 5, y, 11, turn, RED)
        m.p("slope2x2", 9, y, 11, turn, RED)
    for x in range(1, 11):
        m.p("ridge1x2", x, 3, 12, 0, RED)


@model("Step Pyramid", "temple", "three solid terraces of crossed 2x bricks stepping in by two, a shrine of "
       "four 1x1 posts under a 2x4 roof")
def _(m: Model) -> None:
    for k, (lo, hi) in enumerate(((0, 12), (2, 10), (4, 8))):
        fill(m, lo, hi, lo, hi, 2 * k, TAN, along_x=True)
        fill(m, lo, hi, lo, hi, 2 * k + 1, TAN, along_x=False)
    for x, y in ((4, 4), (7, 4), (4, 7), (7, 7)):
        m.column("1x1", x, y, 6, 9, WHITE)
    m.b("2x4", 4, 4, 9, 1, RED)
    m.b("2x4", 4, 6, 9, 1, RED)
    m.b("2x2", 5, 5, 10, 0, RED)


@model("Footbridge", "bridge", "a long narrow deck of two crossed layers on four pairs of 2x2 piers, 1x1 "
       "railing posts under 1x8 handrails")
def _(m: Model) -> None:
    for y in (0, 8, 14, 22):
        for x in (0, 2):
            m.column("2x2", x, y, 0, 4, GREY)
    for x in (0, 2):
        for y in (0, 6, 12, 18):
            m.b("2x6", x, y, 4, 0, BROWN)
        for t, y in (("2x4", 0), ("2x6", 4), ("2x6", 10), ("2x6", 16), ("2x2", 22)):
            m.b(t, x, y, 5, 0, BROWN)
    for x in (0, 3):
        for y in (0, 4, 7, 8, 12, 15, 16, 20, 23):
            m.column("1x1", x, y, 6, 8, BLACK)
        for y in (0, 8, 16):
            m.b("1x8", x, y, 8, 0, BROWN)


@model("Stone Arch Bridge", "bridge", "solid masonry four wide with a corbelled arch (each course stepping in "
       "by one), a 2x6 keystone course, a deck and a one-thick parapet")
def _(m: Model) -> None:
    for x in (0, 2, 4, 14, 16, 18):
        m.b("2x4", x, 0, 0, 0, GREY)
    for y in (0, 2):
        m.b("1x2", 0, y, 1, 0, GREY)
        m.b("2x6", 1, y, 1, 1, GREY)
        m.b("2x6", 13, y, 1, 1, GREY)
        m.b("1x2", 19, y, 1, 0, GREY)
    for x in (0, 2, 4, 6, 12, 14, 16, 18):
        m.b("2x4", x, 0, 2, 0, GREY)
    for y in (0, 2):
        m.b("1x2", 0, y, 3, 0, GREY)
        for x in (1, 7, 13):
            m.b("2x6", x, y, 3, 1, GREY)
        m.b("1x2", 19, y, 3, 0, GREY)
    for x in range(0, 20, 2):
        m.b("2x4", x, 0, 4, 0, TAN)
    m.row_x(0, 20, 0, 5, GREY)
    m.row_x(0, 20, 3, 5, GREY, offset=1)


@model("Gable Barn", "house", "a long barn of one-thick running-bond walls with a wide door, four tie beams "
       "and a pitched roof of 45-degree slopes (3037) in two courses over purlins")
def _(m: Model) -> None:
    w, d = 12, 8
    for z in range(5):
        off = z % 2
        if z < 3:  # the door: x 4..7 open in the front wall
            m.row_x(0, 4, 0, z, RED, offset=off)
            m.row_x(8, w, 0, z, RED, offset=off)
        else:
            m.row_x(0, w, 0, z, RED, offset=off)
        m.row_x(0, w, d - 1, z, RED, offset=off)
        for x in (0, w - 1):
            m.row_y(x, 1, d - 1, z, RED, offset=1 - off)
    for x in (0, 4, 7, 11):
        m.b("1x8", x, 0, 5, 0, BROWN)
    for y in range(2, 6):
        m.row_x(0, w, y, 6, BROWN, offset=y % 2)
    for turn, y6, y7 in ((0, 0, 2), (2, 6, 4)):
        for x in (0, 4, 8):
            m.p("slope4x2", x, y6, 6, turn, GREY)
            m.p("slope4x2", x, y7, 7, turn, GREY)


@model("Town House", "house", "a narrow four-storey house of one-thick walls: a front door, two-wide windows "
       "front and back on every storey (only at the back on the ground floor), a flat roof, a 1x1 chimney")
def _(m: Model) -> None:
    w, d = 6, 5
    for z in range(16):
        off = z % 2
        storey, k = divmod(z, 4)
        for y in (0, d - 1):
            door = y == 0 and storey == 0 and k < 3
            window = storey > 0 and k in (1, 2) or y > 0 and storey == 0 and k in (1, 2)
            if door or window:
                m.row_x(0, 2, y, z, WHITE)
                m.row_x(4, w, y, z, WHITE)
            else:
                m.row_x(0, w, y, z, WHITE, offset=off)
        for x in (0, w - 1):
            m.row_y(x, 1, d - 1, z, WHITE, offset=1 - off)
    m.b("2x6", 0, 0, 16, 1, GREY)
    m.b("2x6", 0, 2, 16, 1, GREY)
    m.b("1x6", 0, 4, 16, 1, GREY)
    m.column("1x1", 4, 3, 17, 19, RED)


@model("Station Bench", "bench", "a long bench on three supports, a seat of 1x6 planks "
       "under 2x2 and 1x2 tiles (3068b, 3069b), a back rail on four 1x1 posts")
def _(m: Model) -> None:
    for z in range(3):
        m.b("1x4", 0, 0, z, 0, BLACK)
        m.b("1x4", 11, 0, z, 0, BLACK)
        m.b("2x4", 5, 0, z, 0, BLACK)
    for y in range(4):
        m.b("1x6", 0, y, 3, 1, BROWN)
        m.b("1x6", 6, y, 3, 1, BROWN)
    for x in range(0, 12, 2):
        m.p("tile2x2", x, 0, 4, 0, TAN)
        m.p("tile1x2", x, 2, 4, 0, TAN)
    for x in (0, 5, 6, 11):
        m.column("1x1", x, 3, 4, 7, BLACK)
    m.b("1x6", 0, 3, 7, 1, BROWN)
    m.b("1x6", 6, 3, 7, 1, BROWN)


@model("Biplane", "plane", "a two-wide fuselage, two wings of 1x8s three rows deep joined by 1x1 struts "
       "and cabane posts, a propeller bar, a tailplane and a fin")
def _(m: Model) -> None:
    m.b("2x6", 7, 0, 0, 0, WHITE)
    m.b("2x6", 7, 6, 0, 0, WHITE)
    m.b("2x2", 7, 12, 0, 0, WHITE)
    for y in (1, 5, 9):
        m.b("2x4", 7, y, 1, 0, WHITE)
    m.b("1x4", 6, 0, 1, 1, BLACK)
    for z in (2, 6):
        for y in (3, 4, 5):
            m.b("1x8", 0, y, z, 1, YELLOW)
            m.b("1x8", 8, y, z, 1, YELLOW)
    for x, y in ((2, 3), (2, 5), (13, 3), (13, 5), (7, 4), (8, 4)):
        m.column("1x1", x, y, 3, 6, BLACK)
    m.b("1x6", 5, 12, 2, 1, YELLOW)
    m.column("1x1", 7, 12, 3, 5, RED)


@model("Milking Stool", "stool", "a low three-legged stool: 1x1 legs in a triangle under a 6x6 seat of two "
       "crossed layers of 2x6 bricks")
def _(m: Model) -> None:
    for x, y in ((0, 0), (5, 0), (2, 5)):
        m.column("1x1", x, y, 0, 4, BROWN)
    for y in (0, 2, 4):
        m.b("2x6", 0, y, 4, 1, TAN)
    for x in (0, 2, 4):
        m.b("2x6", x, 0, 5, 0, TAN)


@model("Bunk Bed", "bed", "two bunks one above the other on 1x1 corner posts, each a mattress of 1x6 "
       "planks crossed, a ladder of 1x1 rails and 1x4 rungs, a head rail")
def _(m: Model) -> None:
    corners = ((0, 0), (5, 0), (0, 11), (5, 11))
    for z0 in (0, 5):
        for x, y in corners:
            m.column("1x1", x, y, z0, z0 + 2, BROWN)
        m.b("1x6", 0, 0, z0 + 2, 1, BROWN)
        if z0 == 0:
            m.b("1x6", 0, 11, 2, 1, BROWN)
        else:
            m.b("2x6", 0, 11, 7, 1, BROWN)  # reaching over the ladder's top
        for x in range(6):
            m.b("1x6", x, 0, z0 + 3, 0, WHITE)
            m.b("1x6", x, 6, z0 + 3, 0, WHITE)
        for y in range(12):
            m.b("1x6", 0, y, z0 + 4, 1, BLUE)
    for x in (0, 5):
        m.column("1x1", x, 0, 10, 12, BROWN)
    m.b("1x6", 0, 0, 12, 1, BROWN)
    for z in range(7):
        if z in (2, 5):
            m.b("1x4", 1, 12, z, 1, BROWN)
        else:
            m.b("1x1", 1, 12, z, 0, BROWN)
            m.b("1x1", 4, 12, z, 0, BROWN)


@model("Open Cube Shelf", "bookshelf", "a wide low shelf two deep with no back: 1x2 uprights between "
       "shelves of two crossed layers, three open compartments a row")
def _(m: Model) -> None:
    for z0 in (0, 5):
        if z0 == 0:
            m.b("2x6", 0, 0, 0, 1, WHITE)
            m.b("2x6", 6, 0, 0, 1, WHITE)
            m.b("2x2", 12, 0, 0, 0, WHITE)
        for x in (0, 5, 8, 13):
            m.column("1x2", x, 0, z0 + 1, z0 + 4, BROWN)
        m.b("2x6", 0, 0, z0 + 4, 1, WHITE)
        m.b("2x2", 6, 0, z0 + 4, 0, WHITE)
        m.b("2x6", 8, 0, z0 + 4, 1, WHITE)
        m.b("2x4", 0, 0, z0 + 5, 1, WHITE)
        m.b("2x6", 4, 0, z0 + 5, 1, WHITE)
        m.b("2x4", 10, 0, z0 + 5, 1, WHITE)


@model("Corner Sofa", "sofa", "an L-shaped sofa: a base of crossed 2x bricks, a one-thick back along both "
       "outer sides, four cushions and low armrests at both ends")
def _(m: Model) -> None:
    fill(m, 0, 12, 0, 4, 0, GREY, along_x=True)
    fill(m, 0, 4, 4, 12, 0, GREY, along_x=False)
    fill(m, 0, 12, 0, 4, 1, GREY, along_x=False)
    fill(m, 0, 4, 4, 12, 1, GREY, along_x=True)
    for z in range(2, 5):
        m.row_x(0, 12, 0, z, BLUE, offset=z % 2)
        m.row_y(0, 1, 12, z, BLUE, offset=1 - z % 2)
    m.b("2x4", 2, 1, 2, 1, RED)
    m.b("2x4", 6, 1, 2, 1, RED)
    m.b("2x4", 1, 4, 2, 0, RED)
    m.b("2x2", 1, 8, 2, 0, RED)
    for z in (2, 3):
        m.row_y(11, 1, 4, z, BLUE)
        m.row_x(1, 4, 11, z, BLUE)


@model("Lighthouse", "tower", "a tall slim 4x4 tower of one-thick walls in red and white bands on a 6x6 "
       "base, a gallery of 2x6s, a lantern of 1x1 posts and a cap")
def _(m: Model) -> None:
    fill(m, 0, 6, 0, 6, 0, GREY, along_x=True)
    fill(m, 0, 6, 0, 6, 1, GREY, along_x=False)
    for z in range(2, 18):
        off, colour = z % 2, RED if (z // 3) % 2 else WHITE
        m.row_x(1, 5, 1, z, colour, offset=off)
        m.row_x(1, 5, 4, z, colour, offset=off)
        m.row_y(1, 2, 4, z, colour)
        m.row_y(4, 2, 4, z, colour)
    for y in (0, 2, 4):
        m.b("2x6", 0, y, 18, 1, BLACK)
    for x, y in ((1, 1), (4, 1), (1, 4), (4, 4)):
        m.column("1x1", x, y, 19, 21, YELLOW)
    m.b("2x4", 1, 1, 21, 1, RED)
    m.b("2x4", 1, 3, 21, 1, RED)
    m.b("2x2", 2, 2, 22, 0, BLACK)


@model("Sports Coupe", "car", "a low car on 1x2 wheels: a bonnet and a windscreen of 45-degree slopes "
       "(3037, 3039), a sloping tail, a roof of 2x2 and 1x2 tiles (3068b, 3069b)")
def _(m: Model) -> None:
    for x, y in ((0, 1), (5, 1), (0, 9), (5, 9)):
        m.b("1x2", x, y, 0, 0, BLACK)
    for x in (0, 2, 4):
        m.b("2x6", x, 0, 1, 0, RED)
        m.b("2x6", x, 6, 1, 0, RED)
    for y in (2, 4, 6, 8, 10):
        m.b("2x6", 0, y, 2, 1, RED)
    for y in (5, 7):
        m.b("2x6", 0, y, 3, 1, RED)
    for z, y, turn in ((2, 0, 0), (3, 3, 0), (3, 9, 2)):
        m.p("slope4x2", 0, y, z, turn, RED)
        m.p("slope2x2", 4, y, z, turn, RED)
    for x in (0, 2, 4):
        m.p("tile2x2", x, 4, 4, 0, BLACK)
        m.p("tile2x2", x, 6, 4, 0, BLACK)
        m.p("tile1x2", x, 8, 4, 0, BLACK)


@model("Narrowboat", "boat", "a canal boat four wide and twenty-two long: a flat hull, one-thick sides, a "
       "long cabin with windows, a roof of 1x4 beams under long bricks and a 1x1 chimney")
def _(m: Model) -> None:
    for x in (0, 2):
        for y in (0, 6, 12):
            m.b("2x6", x, y, 0, 0, BLACK)
        m.b("2x4", x, 18, 0, 0, BLACK)
    for x in (0, 3):
        m.row_y(x, 0, 22, 1, GREEN, offset=1)
    m.row_x(1, 3, 0, 1, GREEN)
    m.row_x(1, 3, 21, 1, GREEN)
    for x in (0, 3):
        m.row_y(x, 4, 18, 2, RED)
        for y in (4, 8, 12, 16):  # the cabin's side windows between these
            m.b("1x2", x, y, 3, 0, RED)
    for z in (1, 2, 3):  # the cabin's end walls, on bulkheads across the hull
        m.row_x(1, 3, 4, z, RED)
        m.row_x(1, 3, 17, z, RED)
    for y in (4, 5, 8, 9, 12, 13, 16, 17):  # roof beams across, over the pillars
        m.b("1x4", 0, y, 4, 1, GREEN)
    for x in range(4):
        m.b("1x8", x, 4, 5, 0, GREEN)
        m.b("1x6", x, 12, 5, 0, GREEN)
    m.column("1x1", 1, 15, 6, 8, BLACK)


@model("Wardrobe", "cabinet", "a tall narrow wardrobe: a closed box of one-thick running-bond walls, "
       "two door handles standing out, a top of 2x4s")
def _(m: Model) -> None:
    w, h = 8, 14
    for z in range(h):
        off = z % 2
        m.row_x(0, w, 4, z, BROWN, offset=off)
        m.row_y(0, 1, 4, z, BROWN, offset=1 - off)
        m.row_y(w - 1, 1, 4, z, BROWN, offset=1 - off)
        if z == 6:
            m.row_x(1, 3, 1, z, TAN)
            m.b("1x2", 3, 0, z, 0, BLACK)
            m.b("1x2", 4, 0, z, 0, BLACK)
            m.row_x(5, w - 1, 1, z, TAN)
        else:
            m.row_x(1, w - 1, 1, z, TAN, offset=off)
    for x in (0, 4):
        for y in (1, 3):
            m.b("2x4", x, y, h, 1, BROWN)


@model("Mushroom Lamp", "lamp", "a foot of four 45-degree slopes (3039) round a 2x2, two thin 1x1 stems on "
       "its diagonal, a 4x4 shade of crossed 2x4s and a 2x2 tile (3068b) on top")
def _(m: Model) -> None:
    m.b("2x2", 2, 2, 0, 0, GREY)
    for x, y, turn in ((2, 0, 0), (0, 2, 1), (2, 4, 2), (4, 2, 3)):
        m.p("slope2x2", x, y, 0, turn, GREY)
    for x in (2, 3):  # one 1x1 stem under a shade off its centre does not stand: two, balanced
        m.column("1x1", x, x, 1, 10, WHITE)
    m.b("2x4", 1, 1, 10, 1, YELLOW)
    m.b("2x4", 1, 3, 10, 1, YELLOW)
    m.b("2x4", 1, 1, 11, 0, YELLOW)
    m.b("2x4", 3, 1, 11, 0, YELLOW)
    m.p("tile2x2", 2, 2, 12, 0, WHITE)
