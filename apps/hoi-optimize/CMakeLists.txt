if(TARGET hoi::splat AND TARGET hoi::store AND TARGET hoi::body)
  hoi_add_app(hoi-optimize SOURCES main.cc DEPS hoi::splat hoi::store hoi::body hoi::image CLI11::CLI11)
endif()
