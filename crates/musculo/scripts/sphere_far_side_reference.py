"""OpenSim 4.6's length of a path over a quadrant-constrained WrapSphere that wraps the far way
round: the branch in which `WrapSphere::wrapLine` sets the surface length to
`-r (2 pi - theta)`, so that the path's total length is negative.

The case is the one proptest found (`tests/wrap_properties.rs`): a sphere of radius 0.03 m at
ground's origin with quadrant `-y`, two path points on ground. The test
`sphere_far_side_wrap_is_opensims_negative_length` in `tests/wrap_opensim.rs` holds arthro's
length to the number this prints.

Run (needs `pip install opensim==4.6`):

    python3 crates/musculo/scripts/sphere_far_side_reference.py
"""

import math

import opensim as osim

P1 = (-0.015901980117925013, 0.0019287100113390687, -0.026702985364955988)
P2 = (0.015901980117925013, 0.034198543063157436, 0.007945266737321804)

model = osim.Model()
ground = model.getGround()
sphere = osim.WrapSphere()
sphere.setName("sphere")
sphere.set_radius(0.03)
sphere.set_quadrant("-y")
ground.addWrapObject(sphere)
actuator = osim.PathActuator()
actuator.setName("path")
actuator.addNewPathPoint("p1", ground, osim.Vec3(*P1))
actuator.addNewPathPoint("p2", ground, osim.Vec3(*P2))
model.addForce(actuator)
actuator.updGeometryPath().addPathWrap(sphere)
state = model.initSystem()
print(f"length {actuator.getGeometryPath().getLength(state)!r} m")
print(f"straight {math.dist(P1, P2)!r} m")
