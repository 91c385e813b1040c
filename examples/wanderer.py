# Wanderer for the `sandbox` scenario: drive around and turn away from walls.

turns = 0
while True:
    if distance(0) < 25 or touch(0):
        turns = turns + 1
        motors(40, -40)                   # spin right on the spot ...
        wait(400 + (turns % 5) * 150)     # ... for a different time each turn, so it explores
    else:
        motors(50, 50)
    wait(10)
