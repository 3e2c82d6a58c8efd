hoi_add_app(hoi-coarse SUMMARY "depth-based coarse object placement (Open3DHOI Algorithm 1)" SOURCES main.cc DEPS hoi::coarse hoi::store hoi::body CLI11::CLI11)
