x = [0]
while True:
    wait(1)
    x = x + x
