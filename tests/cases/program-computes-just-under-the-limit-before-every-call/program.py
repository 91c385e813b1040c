while True:
    n = 0
    while n < 150000:
        n = n + 1
    light(0)
