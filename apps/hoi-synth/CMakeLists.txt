if(TARGET hoi::synth)
  hoi_add_app(hoi-synth SOURCES main.cc DEPS hoi::synth CLI11::CLI11)
endif()
