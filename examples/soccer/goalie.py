# Goalie: guard your goal. Stay a little in front of it and slide sideways to
# stay between the ball and the goal; rush out to clear a ball that comes close.
# A simpler goalie than the built-in bot:goalie (which works out where it stands
# from all four distance sensors, as striker.py does). For the omni-wheel soccer robot.
#
# Distance sensors: 0 front, 1 left, 2 back, 3 right. Facing the goal we attack
# (heading() = 0), sensor 2 looks at the wall behind our own goal.

from math import atan2, degrees, radians, sin, sqrt

KEEP_BACK = 14   # cm between the back sensor and the wall behind
SIDE_LIMIT = 55  # stop sliding when a side sensor sees the wall closer than this

def blocked(sideways, left, right):
    # Sliding that way would take us too close to a side wall.
    return (sideways > 0 and left < SIDE_LIMIT) or (sideways < 0 and right < SIDE_LIMIT)


while True:
    turn = max(-60, min(60, -heading() * 0.8))
    back = distance(2)
    left = distance(1)
    right = distance(3)
    seen = ball()
    if seen is not None and seen[1] > 75 and abs(seen[0]) < 35:
        drive(seen[0], 80, turn)      # the ball is close in front: clear it
        kick()
        wait(20)
        continue
    forward = max(-60, min(60, (KEEP_BACK - back) * 3))
    # A robot that never moves is called damaged, so patrol a little while the ball is straight ahead.
    patrol = 12 if (time() // 1500) % 2 == 0 else -12
    sideways = patrol
    if seen is not None:
        towards = max(-60, min(60, sin(radians(seen[0])) * 70))
        if abs(towards) >= 8:
            sideways = towards
    if blocked(sideways, left, right):
        # Not into the side wall: patrol back towards the middle instead.
        sideways = -patrol if blocked(patrol, left, right) else patrol
    drive(degrees(atan2(sideways, forward)), min(80, sqrt(forward * forward + sideways * sideways)), turn)
    wait(20)
