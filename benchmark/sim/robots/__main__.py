from benchmark.sim.robots import write_assets

for p in write_assets():
    print(p)
