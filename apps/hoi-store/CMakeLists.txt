hoi_add_app(hoi-store SUMMARY "create, fill, inspect and export a hoikit annotation store" SOURCES main.cc DEPS hoi::store hoi::core CLI11::CLI11)
