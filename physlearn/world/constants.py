"""Every physical constant of the pucks world, in one place.

Values follow the reference Box2D simulator (docs/world.md). Units: metres,
seconds, and Box2D body masses (nominal mass used as density).
"""

from __future__ import annotations

import math

ARENA_WIDTH = 6.0
ARENA_HEIGHT = 4.0
WALL_HALF_THICKNESS = 0.2
PUCK_RADIUS = 0.25
N_PUCKS = 4
PUCK_NAMES = ("A", "B", "C", "D")

#: Inner faces of the walls.
WALL_X_MIN = WALL_HALF_THICKNESS
WALL_X_MAX = ARENA_WIDTH - WALL_HALF_THICKNESS
WALL_Y_MIN = WALL_HALF_THICKNESS
WALL_Y_MAX = ARENA_HEIGHT - WALL_HALF_THICKNESS

#: Where a puck's centre may be: the free interior.
CENTRE_X_MIN = WALL_X_MIN + PUCK_RADIUS
CENTRE_X_MAX = WALL_X_MAX - PUCK_RADIUS
CENTRE_Y_MIN = WALL_Y_MIN + PUCK_RADIUS
CENTRE_Y_MAX = WALL_Y_MAX - PUCK_RADIUS

#: Box2D polygons carry a skin (their radius); a puck within it of a wall is in (discrete) contact at the start
#: of a step, even before it touches the face. Box2D 2.1 meant 2 * linearSlop (b2_polygonRadius), but Box2DWeb
#: computes that before it defines b2_linearSlop (NaN) and never uses it: polygons keep b2Shape's default radius,
#: b2_linearSlop itself. The reference's bounces agree (the wall contact arm, walls.CONTACT_ARM).
POLYGON_SKIN = 0.005

FPS = 60
DT = 1.0 / FPS

LIGHT_MASS = 1.0
HEAVY_MASS = 2.0
#: Nominal mass was passed to Box2D as density: body mass = nominal * disc area.
PUCK_AREA = math.pi * PUCK_RADIUS**2

PUCK_FRICTION = 0.05
PUCK_RESTITUTION = 0.98
#: Walls got friction and restitution in swapped order in the original code.
WALL_FRICTION = 0.98
WALL_RESTITUTION = 0.05
#: Box2D mixes friction as sqrt(f1 f2) and restitution as max(e1, e2).
PUCK_PUCK_FRICTION = math.sqrt(PUCK_FRICTION * PUCK_FRICTION)
PUCK_PUCK_RESTITUTION = max(PUCK_RESTITUTION, PUCK_RESTITUTION)
PUCK_WALL_FRICTION = math.sqrt(PUCK_FRICTION * WALL_FRICTION)
PUCK_WALL_RESTITUTION = max(PUCK_RESTITUTION, WALL_RESTITUTION)
#: Contacts approaching slower than this are inelastic (b2_velocityThreshold).
RESTITUTION_VELOCITY_THRESHOLD = 1.0
#: Overlap Box2D tolerates between pucks (b2_linearSlop).
LINEAR_SLOP = 0.005

FREE_DAMPING = 0.05
HELD_DAMPING = 10.0

#: Impulse on the held puck per frame, per metre from puck centre to cursor.
DRAG_IMPULSE_GAIN = 0.2
#: A click grabs the nearest puck whose centre is within this distance of the cursor.
GRAB_RADIUS = PUCK_RADIUS

CURSOR_START = (3.0, 2.0)
CURSOR_ACCELERATION = 1.0
CURSOR_DECAY = 0.9

FRAMES_PER_ACTION = 5
OPENING_FRAMES = 5
TRIAL_FRAMES = 1800
START_SPEED_LIMIT = 10.0
#: The fastest start speed a trial spec may give a puck (m/s). Random starts stay below 10 * sqrt(2); at 1,000 m/s
#: a puck crosses the arena in a frame and the wall solver divided by zero.
MAX_START_SPEED = 100.0

STRENGTH_VALUES = (-3.0, 0.0, 3.0)
