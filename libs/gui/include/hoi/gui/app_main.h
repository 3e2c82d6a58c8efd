#pragma once
// The bootstrap shared by the Qt annotation apps (hoi-filter, hoi-align): once an app has parsed
// its command line, create the QApplication, open the window on the first claimable sample and
// run the event loop.
#include <QMainWindow>

#include <functional>
#include <memory>
#include <string>

namespace hoi::gui {

// Creates the QApplication (organisation "hoikit", application `name`; Qt's own options in argv,
// e.g. -platform, are taken by Qt), logs at info, builds the window with `make_window`, shows it
// and calls `open_first` on it; when that returns false the status bar reads "no sample could be
// claimed". Returns the event loop's exit code, or 1 with "<name>: <message>" on stderr when
// building, opening or running the window throws.
int RunWindowApp(int& argc, char** argv, const std::string& name,
                 const std::function<std::unique_ptr<QMainWindow>()>& make_window,
                 const std::function<bool(QMainWindow&)>& open_first);

// The same for a window type with `Window(const Options&)` and `bool Window::OpenFirst()`.
template <class Window, class Options>
int RunWindowApp(int& argc, char** argv, const std::string& name, const Options& options) {
  return RunWindowApp(
      argc, argv, name, [&options]() -> std::unique_ptr<QMainWindow> { return std::make_unique<Window>(options); },
      [](QMainWindow& window) { return static_cast<Window&>(window).OpenFirst(); });
}

}  // namespace hoi::gui
