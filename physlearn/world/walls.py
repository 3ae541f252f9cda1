"""Where a wall contact acts on a puck, and the spin of a puck rolling along a wall.

The walls' contacts themselves, discrete (a puck within the walls' skin at the start of a step) and at the moment
of impact (Box2D's time of impact), are solved with the other contacts of the step in
:mod:`physlearn.world.contacts`. The observer's first-frame spin guess (:mod:`physlearn.observer.replay`) needs
the geometry below.
"""

from __future__ import annotations

import numpy as np

from physlearn.world.constants import POLYGON_SKIN, PUCK_RADIUS

#: Sign of (omega x r) along the tangent for each axis's contact, r = -normal * arm (axis 0: a side wall, 1: the
#: floor or ceiling).
_SPIN_SIGN = np.array([-1.0, 1.0])
#: Distance from a puck's centre to its wall contact point at an impact. Box2D puts the contact point halfway
#: between the circle's surface and the polygon's skin (b2WorldManifold): ``(d + PUCK_RADIUS - POLYGON_SKIN) / 2``
#: for a centre ``d`` from the face, a little inside the rim. At an impact the centre is ``PUCK_RADIUS`` from the
#: face (a discrete contact in the skin is solved where the puck is). Checked against the reference's bounces: the
#: tangential velocity a first bounce keeps gives the arm to 1e-5 m.
CONTACT_ARM = PUCK_RADIUS - POLYGON_SKIN / 2


def rolling_spin(tangent_velocity: np.ndarray, axis: int, normal: float) -> np.ndarray:
    """The spin at which a puck touching a wall rolls along it without slipping (its contact point at rest).

    ``axis`` is the wall's normal axis (0: a side wall, 1: the floor or ceiling) and ``normal`` the face's inward
    normal along it (+1 for the low face, -1 for the high one); ``tangent_velocity`` is the velocity along the face.
    It is where a sticking bounce at an impact leaves the spin.
    """
    return -tangent_velocity / (_SPIN_SIGN[axis] * normal * CONTACT_ARM)
