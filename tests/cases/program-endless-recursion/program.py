def forever(n):
    return forever(n + 1)

motors(20, 20)
forever(0)
