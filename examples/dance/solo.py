# Dance solo: a routine in bars of 4 beats, every move started on a beat.
# Run it:  arena run dance-stage --program robot1=examples/dance/solo.py --music pop-beat
#
# beat() is the music's beat now; wait_until_beat(n) waits for beat n, so a move
# that starts after it starts exactly on the beat. spin(), arc() and shake() are
# dance moves written with motors() and wait_beats() (their code is in
# docs/robot-api.md). The routine keeps its own beat counter, n, and starts
# every step with wait_until_beat(n): that way a late step never makes the
# steps after it late.

def step(n, left, right, colour):
    wait_until_beat(n)
    led(colour)
    motors(left, right)

n = 4                              # a bar of stillness first: the start pose
while True:
    step(n, 40, 40, "green")       # bar 1: forward and back
    step(n + 2, -40, -40, "blue")
    wait_until_beat(n + 4)         # bar 2: a full spin each way
    led("red")
    spin(2, 50)
    wait_until_beat(n + 6)
    led("yellow")
    spin(2, -50)
    wait_until_beat(n + 8)         # bar 3: a wave of arcs, there and back
    led("purple")
    arc(2, 30, 15)
    wait_until_beat(n + 10)
    led("cyan")
    arc(2, -30, 15)
    wait_until_beat(n + 12)        # bar 4: shake on the spot, then a pose
    led("white")
    shake(2)
    step(n + 14, 0, 0, "off")
    n = n + 16
