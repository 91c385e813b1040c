# The flower (robot3) in "The sun, the bee and the flower" - see sun.py.
# It opens in act 1 (a colour a bar), sways in act 2 while the bee visits, and
# dances with everyone in act 3.

colours = ["green", "green", "pink", "pink", "red", "red", "purple"]
for i in range(7):                 # act 1: the flower opens
    wait_until_beat(4 + 4 * i)
    led(colours[i])
sway = 1
for n in range(32, 64, 4):         # act 2: sway left and right, a bar each
    wait_until_beat(n)
    motors(-25 * sway, 25 * sway)
    wait_until_beat(n + 1)
    stop()
    sway = -sway
n = 64
while True:                        # act 3
    wait_until_beat(n)
    led("pink")
    spin(2, 50)
    wait_until_beat(n + 2)
    led("purple")
    n = n + 4
