print(light(1))
print(light(2))
