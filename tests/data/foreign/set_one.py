"""The first twenty foreign models (``author.py`` writes them), placed brick by brick: every
brick is explicit (a few helpers stack a column of one brick or lay a row in running bond, the
way one builds in an LDraw editor), nothing comes from the object library's generators."""

from __future__ import annotations

from builder_kit import (  # the kit beside author.py (the script's folder is on sys.path)
    BLACK,
    BLUE,
    BROWN,
    GREEN,
    GREY,
    ORANGE,
    RED,
    SIZE,
    TAN,
    WHITE,
    YELLOW,
    Model,
    model,
    ring2,
)


@model("Ladder Back Chair", "chair", "1x1 stacked legs, a seat of crossed 1x6 planks, back posts with three rails")
def _(m: Model) -> None:
    for x, y in ((0, 0), (5, 0), (0, 5), (5, 5)):
        m.column("1x1", x, y, 0, 5, BROWN)
    for x in range(6):
        m.b("1x6", x, 0, 5, 0, TAN)
    for y in range(6):
        m.b("1x6", 0, y, 6, 1, TAN)
    for z in range(7, 14):
        if z in (9, 11, 13):
            m.b("1x6", 0, 5, z, 1, BROWN)
        else:
            m.b("1x1", 0, 5, z, 0, BROWN)
            m.b("1x1", 5, 5, z, 0, BROWN)


@model("Chunky Armchair", "chair", "2x2 legs, a seat of 2x4s, a solid back two thick and armrests on 2x2 posts")
def _(m: Model) -> None:
    for x, y in ((0, 0), (6, 0), (0, 6), (6, 6)):
        m.column("2x2", x, y, 0, 3, BLACK)
    for x in (0, 2, 4, 6):
        m.b("2x4", x, 0, 3, 0, BLUE)
        m.b("2x4", x, 4, 3, 0, BLUE)
    for y in (0, 2, 4, 6):
        m.b("2x4", 0, y, 4, 1, BLUE)
        m.b("2x4", 4, y, 4, 1, BLUE)
    for z in range(5, 11):
        if z % 2:
            m.b("2x4", 0, 6, z, 1, BLUE)
            m.b("2x4", 4, 6, z, 1, BLUE)
        else:
            m.b("2x2", 0, 6, z, 0, BLUE)
            m.b("2x4", 2, 6, z, 1, BLUE)
            m.b("2x2", 6, 6, z, 0, BLUE)
    for x in (0, 6):
        m.column("2x2", x, 0, 5, 7, BLUE)
        m.b("2x6", x, 0, 7, 0, BLUE)


@model("Dining Table", "table", "2x2 legs six high under a top of two crossed layers of 2x6 bricks")
def _(m: Model) -> None:
    for x, y in ((0, 0), (10, 0), (0, 4), (10, 4)):
        m.column("2x2", x, y, 0, 6, BROWN)
    for x in (0, 6):
        for y in (0, 2, 4):
            m.b("2x6", x, y, 6, 1, TAN)
    for x in (0, 2, 4, 6, 8, 10):
        m.b("2x6", x, 0, 7, 0, TAN)


@model("Coffee Table", "table", "a long low table: 1x2 legs, a top of 2x6 bricks crossed by 1x8s")
def _(m: Model) -> None:
    for x, y in ((0, 0), (14, 0), (0, 5), (14, 5)):
        m.column("1x2", x, y, 0, 4, BLACK, ori=1)
    for x in range(0, 16, 2):
        m.b("2x6", x, 0, 4, 0, WHITE)
    for y in range(6):
        m.b("1x8", 0, y, 5, 1, WHITE)
        m.b("1x8", 8, y, 5, 1, WHITE)


@model("Four Poster Bed", "bed", "a double bed: 2x2 posts, a frame and mattress, two pillows, a tall headboard")
def _(m: Model) -> None:
    for x, y in ((0, 0), (8, 0), (0, 14), (8, 14)):
        m.column("2x2", x, y, 0, 2, BROWN)
    for y in range(0, 16, 4):
        for x in (0, 2, 4, 6, 8):
            m.b("2x4", x, y, 2, 0, BROWN)
    for y in range(1, 13, 2):  # mattress rows across the frame's joints
        m.b("2x6", 0, y, 3, 1, WHITE)
        m.b("2x4", 6, y, 3, 1, WHITE)
    for x in (1, 6):
        m.b("1x4", x, 12, 4, 1, WHITE)
    for z in range(3, 10):
        m.row_x(0, 10, 14, z, BROWN, offset=z % 2)
        m.row_x(0, 10, 15, z, BROWN, offset=(z + 1) % 2)


@model("Tall Bookcase", "bookshelf", "running-bond side walls and back, four shelves, the top one the top")
def _(m: Model) -> None:
    for z in range(0, 13):
        if z % 4 == 0:
            for y in range(3):
                m.b("1x6", 0, y, z, 1, BROWN)
                m.b("1x4", 6, y, z, 1, BROWN)
        else:
            m.row_y(0, 0, 3, z, BROWN, offset=z % 2)
            m.row_y(9, 0, 3, z, BROWN, offset=z % 2)
            m.row_x(1, 9, 2, z, TAN, offset=z % 2)


@model("Hatchback", "car", "2x2 wheels, a chassis of 2x6 bricks, a body, a windscreen frame and a roof")
def _(m: Model) -> None:
    for x, y in ((0, 1), (4, 1), (0, 9), (4, 9)):
        m.b("2x2", x, y, 0, 0, BLACK)
    for x in (0, 2, 4):
        m.b("2x6", x, 0, 1, 0, RED)
        m.b("2x6", x, 6, 1, 0, RED)
    for y in (0, 4, 8):
        for x in (0, 2, 4):
            m.b("2x4", x, y, 2, 0, RED)
    for z in (3, 4):
        m.b("1x6", 0, 2, z, 1, WHITE)
        m.b("1x6", 0, 8, z, 1, WHITE)
        m.b("1x1", 0, 5, z, 0, WHITE)
        m.b("1x1", 5, 5, z, 0, WHITE)
    for x in (0, 2, 4):
        m.b("2x6", x, 2, 5, 0, RED)
    m.b("1x2", 0, 8, 5, 1, RED)
    m.b("1x4", 2, 8, 5, 1, RED)


@model("Two Seater Sofa", "sofa", "a base of crossed 2x6 layers, two cushions, stacked armrests and a back two thick")
def _(m: Model) -> None:
    for x in range(0, 12, 2):
        m.b("2x6", x, 0, 0, 0, GREY)
    for y in (0, 2, 4):
        m.b("2x6", 0, y, 1, 1, GREY)
        m.b("2x6", 6, y, 1, 1, GREY)
    for x in (2, 6):
        m.b("2x4", x, 0, 2, 1, ORANGE)
        m.b("2x4", x, 2, 2, 1, ORANGE)
    for x in (0, 10):
        m.column("2x4", x, 0, 2, 5, GREY)
    for z in range(2, 7):
        if z % 2 == 0:
            m.b("2x6", 0, 4, z, 1, GREY)
            m.b("2x6", 6, 4, z, 1, GREY)
        else:
            m.b("2x2", 0, 4, z, 0, GREY)
            m.b("2x6", 2, 4, z, 1, GREY)
            m.b("2x4", 8, 4, z, 1, GREY)


@model("Park Bench", "bench", "1x2 legs under 1x6 cross bars, a seat of 1x8 planks, a back rail on 1x1 posts")
def _(m: Model) -> None:
    for x in (0, 7, 15):
        m.column("1x2", x, 0, 0, 2, GREY)
        m.column("1x2", x, 4, 0, 2, GREY)
        m.b("1x6", x, 0, 2, 0, GREY)
    for x in (0, 8):
        for y in range(6):
            m.b("1x8", x, y, 3, 1, BROWN)
    for x in (0, 7, 15):
        m.column("1x1", x, 5, 4, 8, GREY)
    for x in (0, 8):
        m.b("1x8", x, 5, 8, 1, BROWN)


@model("Cottage", "house", "running-bond walls with a door, a stepped pyramid roof of 2x bricks")
def _(m: Model) -> None:
    w, d = 10, 8
    for z in range(6):
        off = z % 2
        for y in (0, d - 1):
            if y == 0 and z < 4:  # the door: two cells left open in the front wall
                m.row_x(0, 4, y, z, WHITE, offset=off)
                m.row_x(6, w, y, z, WHITE, offset=0)
            else:
                m.row_x(0, w, y, z, WHITE, offset=off)
        for x in (0, w - 1):
            m.row_y(x, 1, d - 1, z, WHITE, offset=1 - off)
    for k in range(5):
        x0, x1, y0, y1 = k, w - k, k, d - k
        z = 6 + k
        if x1 - x0 <= 4 or y1 - y0 <= 4:
            for y in range(y0, y1, 2):
                x = x0
                while x < x1:
                    t = "2x4" if x1 - x >= 4 else "2x2"
                    m.b(t, x, y, z, 1 if t == "2x4" else 0, RED)
                    x += 4 if t == "2x4" else 2
            break
        ring2(m, x0, x1, y0, y1, z, RED, k % 2)


@model("High Wing Plane", "plane", "a two-wide fuselage of 2x6s, a wing of 1x8s across it, a tail and a fin")
def _(m: Model) -> None:
    for z in (0, 1):
        for y in (0, 6, 12):
            m.b("2x6", 7, y, z, 0, WHITE)
    for y in (8, 9, 10):
        m.b("1x8", 0, y, 2, 1, BLUE)
        m.b("1x8", 8, y, 2, 1, BLUE)
    m.b("1x6", 5, 0, 2, 1, BLUE)
    m.b("1x1", 7, 1, 2, 0, RED)
    m.b("1x2", 7, 1, 3, 0, RED)
    m.b("2x2", 7, 14, 2, 0, GREY)


@model("Sailing Dinghy", "boat", "a hull of 2x6s with side walls and a pointed bow, a deck, a 1x1 mast and a cabin")
def _(m: Model) -> None:
    for x in (0, 2, 4):
        m.b("2x6", x, 0, 0, 0, WHITE)
        m.b("2x6", x, 6, 0, 0, WHITE)
    m.b("2x2", 1, 12, 0, 0, WHITE)
    m.b("2x2", 3, 12, 0, 0, WHITE)
    m.b("1x2", 2, 14, 0, 1, WHITE)
    for z in (1, 2):
        m.row_y(0, 0, 12, z, BLUE, offset=z % 2)
        m.row_y(5, 0, 12, z, BLUE, offset=z % 2)
        m.row_x(1, 5, 0, z, BLUE)
        m.b("1x2", 1, 12, z, 0, BLUE)
        m.b("1x2", 4, 12, z, 0, BLUE)
        m.b("1x2", 2, 14, z, 1, BLUE)
    for y in range(0, 12, 2):  # deck planks across the hull, resting on both sides
        m.b("2x6", 0, y, 3, 1, TAN)
    m.b("2x2", 1, 12, 3, 0, TAN)
    m.b("2x2", 3, 12, 3, 0, TAN)
    m.column("1x1", 2, 7, 4, 12, BROWN)
    for z in (4, 5):
        m.b("2x4", 1, 1, z, 1, WHITE)
        m.b("2x4", 1, 3, z, 1, WHITE)


@model("Castle Turret", "tower", "a 6x6 hollow turret in running bond, a floor of 2x6s and crenellations")
def _(m: Model) -> None:
    for z in range(12):
        off = z % 2
        for y in (0, 5):
            m.row_x(0, 6, y, z, GREY, offset=off)
        for x in (0, 5):
            m.row_y(x, 1, 5, z, GREY, offset=1 - off)
    for y in range(0, 6, 2):
        m.b("2x6", 0, y, 12, 1, GREY)
    for x in (0, 2, 4):
        m.b("1x1", x, 0, 13, 0, GREY)
        m.b("1x1", x + 1, 5, 13, 0, GREY)
    for y in (2, 4):
        m.b("1x1", 0, y, 13, 0, GREY)
        m.b("1x1", 5, y - 1, 13, 0, GREY)


@model("Bar Stool", "stool", "a tall stool on 1x1 legs joined by two foot bars, a 4x4 seat two layers thick")
def _(m: Model) -> None:
    for x, y in ((0, 0), (3, 0), (0, 3), (3, 3)):
        m.column("1x1", x, y, 0, 3, BLACK)
        m.column("1x1", x, y, 4, 8, BLACK)
    m.b("1x4", 0, 0, 3, 1, BLACK)
    m.b("1x4", 0, 3, 3, 1, BLACK)
    m.b("2x4", 0, 0, 8, 1, RED)
    m.b("2x4", 0, 2, 8, 1, RED)
    m.b("2x4", 0, 0, 9, 0, RED)
    m.b("2x4", 2, 0, 9, 0, RED)


@model("Flatbed Lorry", "truck", "a tall cab with a windscreen, a long flatbed with side boards, three axles")
def _(m: Model) -> None:
    for y in (1, 4, 15):
        m.b("1x2", 0, y, 0, 0, BLACK)
        m.b("1x2", 5, y, 0, 0, BLACK)
    for y in range(0, 18, 2):
        m.b("2x6", 0, y, 1, 1, GREY)
    for x in (0, 2, 4):
        for y in (0, 6, 12):
            m.b("2x6", x, y, 2, 0, GREY)
    for z in range(3, 6):
        m.b("2x4", 0, 14, z, 0, YELLOW)
        m.b("2x4", 4, 14, z, 0, YELLOW)
        m.b("2x2", 2, 14, z, 0, YELLOW if z < 5 else WHITE)
    m.b("2x6", 0, 14, 6, 1, YELLOW)
    m.b("2x6", 0, 16, 6, 1, YELLOW)
    m.row_y(0, 0, 13, 3, BROWN)
    m.row_y(5, 0, 13, 3, BROWN)
    m.row_x(1, 5, 0, 3, BROWN)


@model("Desk Lamp", "lamp", "a 4x4 foot, a 2x2 stem, a 4x4 disc and a shade ring on it")
def _(m: Model) -> None:
    m.b("2x4", 0, 0, 0, 0, BLACK)
    m.b("2x4", 2, 0, 0, 0, BLACK)
    m.column("2x2", 1, 1, 1, 10, GREY)
    m.b("2x4", 0, 0, 10, 1, GREEN)
    m.b("2x4", 0, 2, 10, 1, GREEN)
    for z in (11, 12):
        m.b("1x4", 0, 0, z, 1, GREEN)
        m.b("1x4", 0, 3, z, 1, GREEN)
        m.b("1x2", 0, 1, z, 0, GREEN)
        m.b("1x2", 3, 1, z, 0, GREEN)


@model("Pine Tree", "tree", "a 2x2 trunk, a crown of stacked squares getting smaller, layers crossing")
def _(m: Model) -> None:
    m.column("2x2", 4, 4, 0, 3, BROWN)
    for z, (lo, hi) in enumerate(((0, 10), (0, 10), (1, 9), (1, 9), (2, 8), (3, 7), (4, 6), (4, 6)), start=3):
        along_x = z % 2 == 1
        for r in range(lo, hi, 2):
            a = lo
            while a < hi:
                n = hi - a
                t = "2x6" if n >= 6 else "2x4" if n >= 4 else "2x2"
                if along_x:
                    m.b(t, a, r, z, 1 if t != "2x2" else 0, GREEN)
                else:
                    m.b(t, r, a, z, 0, GREEN)
                a += SIZE[t][1]


@model("Moon Rocket", "rocket", "a 2x2 body of alternating 2x2 and 1x2 pairs, four 1x1 fins, a 1x1 nose")
def _(m: Model) -> None:
    for z in range(0, 13):
        if z % 2:
            m.b("1x2", 2, 2, z, 0, WHITE)
            m.b("1x2", 3, 2, z, 0, WHITE)
        else:
            m.b("2x2", 2, 2, z, 0, WHITE)
    for z in range(3):
        m.b("1x1", 1, 2, z, 0, RED)
        m.b("1x1", 4, 3, z, 0, RED)
        m.b("1x1", 2, 1, z, 0, RED)
        m.b("1x1", 3, 4, z, 0, RED)
    m.b("1x1", 0, 2, 0, 0, RED)
    m.b("1x1", 5, 3, 0, 0, RED)
    m.b("1x1", 2, 2, 13, 0, RED)


@model("Shunting Engine", "train", "wheels of 1x2 bricks, a chassis of 2x6s, a boiler, a chimney and a cab")
def _(m: Model) -> None:
    for y in (1, 5, 9):
        m.b("1x2", 0, y, 0, 0, BLACK)
        m.b("1x2", 3, y, 0, 0, BLACK)
    for x in (0, 2):
        m.b("2x6", x, 0, 1, 0, BLACK)
        m.b("2x6", x, 6, 1, 0, BLACK)
    m.b("2x6", 1, 6, 2, 0, GREEN)
    m.b("2x4", 1, 7, 3, 0, GREEN)
    m.column("1x1", 1, 10, 4, 6, BLACK)
    for z in range(2, 5):
        m.row_x(0, 4, 0, z, GREEN)
        m.row_x(0, 4, 5, z, GREEN)
        if z % 2 == 0:
            m.b("1x4", 0, 1, z, 0, GREEN)
            m.b("1x4", 3, 1, z, 0, GREEN)
        else:
            m.b("1x2", 0, 2, z, 0, GREEN)
            m.b("1x2", 3, 2, z, 0, GREEN)
    for z in (5, 6):
        m.b("2x6", 0, 0, z, 0, BLACK if z == 6 else GREEN)
        m.b("2x6", 2, 0, z, 0, BLACK if z == 6 else GREEN)


@model("Chest Of Drawers", "cabinet", "a closed box of running-bond walls, drawer fronts with knobs, a top of 2x4s")
def _(m: Model) -> None:
    w, d, h = 8, 5, 9
    for z in range(h):
        off = z % 2
        m.row_x(0, w, d - 1, z, BROWN, offset=off)
        m.row_y(0, 2, d - 1, z, BROWN, offset=1 - off)
        m.row_y(w - 1, 2, d - 1, z, BROWN, offset=1 - off)
        if z in (1, 4, 7):  # a knob: a 2x2 through the front, one row standing out
            m.row_x(0, 3, 1, z, TAN)
            m.b("2x2", 3, 0, z, 0, BLACK)
            m.row_x(5, w, 1, z, TAN)
        else:
            m.row_x(0, w, 1, z, TAN, offset=off)
    for y in (1, 3):
        m.b("2x4", 0, y, h, 1, BROWN)
        m.b("2x4", 4, y, h, 1, BROWN)
