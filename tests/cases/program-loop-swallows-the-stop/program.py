while True:
    try:
        while True:
            pass
    except Exception:
        motors(10, 10)
