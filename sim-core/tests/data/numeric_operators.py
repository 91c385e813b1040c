# Every pair of these numbers under + - * / < <= > >= == != min max and += -= /= and unary -: the edge cases of
# int and float arithmetic (overflow past 64 bits, a zero divisor, 2**53, -0.0, inf, nan, bool). The
# expected output, numeric_operators.cpython.txt, is what CPython 3.11 prints for this file.
big = 9223372036854775807
small = -9223372036854775808
nan = float("nan")
inf = float("inf")
values = [0, 1, -1, 7, -7, 3, big, small, 2**53, 2**53 + 1, -(2**53) - 1, 0.0, -0.0, 0.5, -2.5, 1e308, -1e308, 1e-310, inf, -inf, nan, True, False, 10**20]
ops = 0
for a in values:
    line = []
    for b in values:
        for name in ["+", "-", "*", "/", "<", "<=", ">", ">=", "==", "!="]:
            try:
                if name == "+":
                    r = a + b
                elif name == "-":
                    r = a - b
                elif name == "*":
                    r = a * b
                elif name == "/":
                    r = a / b
                elif name == "<":
                    r = a < b
                elif name == "<=":
                    r = a <= b
                elif name == ">":
                    r = a > b
                elif name == ">=":
                    r = a >= b
                elif name == "==":
                    r = a == b
                else:
                    r = a != b
                line.append(repr(r))
            except Exception as e:
                line.append(type(e).__name__)
            ops += 1
    x = a
    x += 1
    x -= 2.5
    try:
        x /= a
    except ZeroDivisionError:
        x = "zde"
    line.append(repr(x))
    line.append(repr(-a))
    print(" ".join(line))
print(ops)
for a in values:
    print(" ".join(repr(min(a, b)) + "," + repr(max(a, b)) for b in values))
print(min(3, 1, 2), max(3, 1, 2), min([2.5, 1]), max("a", "b"), min(1, 2, key=lambda v: -v))
