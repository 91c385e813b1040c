# Line follower for the `line-oval` scenario.
#
# Floor sensor 0 looks at the left edge of the black line. Over white it reads
# about 90, over black about 6, and half on the edge about 48. We steer so the
# reading stays at 48: the further off we are, the harder we turn.
# (This is a "proportional controller": turn = gain × error.)

TARGET = 48     # light value on the edge of the line
SPEED = 30      # forward power in percent
GAIN = 0.6      # how hard to steer for each unit of error

while True:
    error = light(0) - TARGET          # > 0: too far onto the white, < 0: too far onto the black
    motors(SPEED + GAIN * error, SPEED - GAIN * error)
    wait(10)                           # let the robot move a little before looking again
