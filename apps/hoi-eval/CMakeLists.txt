# hoi-eval: headless batch evaluation of object poses in a store (no Qt, no VTK).
hoi_add_app(hoi-eval SUMMARY "headless batch evaluation of object poses in a store" SOURCES main.cc DEPS hoi::metrics hoi::store hoi::body CLI11::CLI11)
