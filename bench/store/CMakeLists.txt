hoi_add_bench(bench_store SOURCES store_bench.cc DEPS hoi::store hoi::mesh hoi::geometry SQLite::SQLite3)
# SQLite against PostgreSQL over loopback (starts a throw-away cluster: scripts/postgres-test-cluster.sh).
hoi_add_bench(bench_store_backends SOURCES store_backends_bench.cc DEPS hoi::store hoi::geometry PostgreSQL::PostgreSQL)
target_include_directories(bench_store_backends PRIVATE "${HOI_SOURCE_DIR}/libs/testing/include")
target_compile_definitions(bench_store_backends PRIVATE HOI_SOURCE_DIR="${HOI_SOURCE_DIR}"
                           HOI_BINARY_DIR="${CMAKE_BINARY_DIR}")
