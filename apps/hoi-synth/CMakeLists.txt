hoi_add_app(hoi-synth SUMMARY "synthetic human-object interaction samples with ground truth" SOURCES main.cc DEPS hoi::synth CLI11::CLI11)
