hoi_add_app(hoi-body SOURCES main.cc DEPS hoi::body CLI11::CLI11)
