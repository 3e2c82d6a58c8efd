hoi_add_app(hoi-optimize SUMMARY "HOI-Gaussian object pose optimizer (CPU Gaussian splatting)" SOURCES main.cc DEPS hoi::splat hoi::store hoi::body hoi::image CLI11::CLI11)
