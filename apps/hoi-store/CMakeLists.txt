hoi_add_app(hoi-store SOURCES main.cc DEPS hoi::store hoi::core CLI11::CLI11)
