hoi_add_bench(bench_geomesh SOURCES geomesh_bench.cc DEPS hoi::mesh hoi::geometry)
