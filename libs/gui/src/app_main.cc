#include "hoi/gui/app_main.h"

#include <QApplication>
#include <QStatusBar>

#include <exception>
#include <iostream>

#include "hoi/core/log.h"

namespace hoi::gui {

int RunWindowApp(int& argc, char** argv, const std::string& name,
                 const std::function<std::unique_ptr<QMainWindow>()>& make_window,
                 const std::function<bool(QMainWindow&)>& open_first) {
  QApplication app(argc, argv);
  QApplication::setOrganizationName("hoikit");
  QApplication::setApplicationName(QString::fromStdString(name));
  hoi::InitLogging("info");
  try {
    // Destroyed before `app`, inside the try: a window's destructor releases its lease.
    std::unique_ptr<QMainWindow> window = make_window();
    window->show();
    if (!open_first(*window)) window->statusBar()->showMessage("no sample could be claimed");
    return app.exec();
  } catch (const std::exception& e) {
    std::cerr << name << ": " << e.what() << "\n";
    return 1;
  }
}

}  // namespace hoi::gui
