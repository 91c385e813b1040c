# Wanderer for the `sandbox` scenario: drive around and turn away from walls.

turns = 0
while True:
    if distance(0) < 25 or touch(0):
        turns = turns + 1
        if turns % 2 == 0:
            motors(-40, 40)     # spin left
        else:
            motors(40, -40)     # spin right
        wait(400 + (turns % 5) * 120)
    else:
        motors(50, 50)
    wait(10)
