# hoi-eval: headless batch evaluation of object poses in a store (no Qt, no VTK).
if(TARGET hoi::metrics AND TARGET hoi::store)
  hoi_add_app(hoi-eval SUMMARY "headless batch evaluation of object poses in a store" SOURCES main.cc DEPS hoi::metrics hoi::store hoi::body CLI11::CLI11)
endif()
