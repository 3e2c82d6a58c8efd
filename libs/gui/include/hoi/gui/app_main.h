#pragma once
// The bootstrap shared by the Qt annotation apps (hoi-filter, hoi-align): once an app has parsed
// its command line, create the QApplication, open the window on the first claimable sample and
// run the event loop.
#include <QMainWindow>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

namespace hoi::gui {

// Creates the QApplication (organisation "hoikit", application `name`; Qt's own options in argv,
// e.g. -platform, are taken by Qt), logs at info, builds the window with `make_window`, shows it
// and calls `open_first` on it; when that returns false the status bar reads "no sample could be
// claimed". When `make_window` returns null (the user cancelled a start dialog) returns 0
// without a window. Otherwise returns the event loop's exit code, or 1 with "<name>: <message>" on stderr when
// building, opening or running the window throws.
int RunWindowApp(int& argc, char** argv, const std::string& name,
                 const std::function<std::unique_ptr<QMainWindow>()>& make_window,
                 const std::function<bool(QMainWindow&)>& open_first);

// What a window needs that a desktop-menu start (no arguments) lacks: asks for the store with
// a file dialog ("Open annotation store", *.hoidb) when `store` is empty, then for the
// annotator's name (pre-filled with the login name) when `annotator` is empty. Needs a
// QApplication. False when the user cancels a dialog (or leaves the name empty).
bool AskForStartOptions(const std::string& app_name, std::filesystem::path& store, std::string& annotator);

// The same for a window type with `Window(const Options&)` and `bool Window::OpenFirst()`;
// Options has `store` and `annotator`, asked for with AskForStartOptions when empty (a
// cancelled dialog ends the app with exit code 0 and no window).
template <class Window, class Options>
int RunWindowApp(int& argc, char** argv, const std::string& name, Options options) {
  return RunWindowApp(
      argc, argv, name,
      [&options, &name]() -> std::unique_ptr<QMainWindow> {
        if (!AskForStartOptions(name, options.store, options.annotator)) return nullptr;
        return std::make_unique<Window>(options);
      },
      [](QMainWindow& window) { return static_cast<Window&>(window).OpenFirst(); });
}

}  // namespace hoi::gui
