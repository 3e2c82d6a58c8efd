#include "hoi/gui/app_main.h"

#include <pwd.h>
#include <unistd.h>

#include <QApplication>
#include <QFileDialog>
#include <QInputDialog>
#include <QStatusBar>
#include <cstdlib>
#include <exception>
#include <iostream>

#include "hoi/core/log.h"

namespace hoi::gui {

namespace {

// The login name (passwd entry of the real user, else $USER), as the default annotator name.
QString LoginName() {
  if (const passwd* pw = getpwuid(getuid()); pw != nullptr && pw->pw_name != nullptr) return QString(pw->pw_name);
  const char* user = std::getenv("USER");
  return user != nullptr ? QString(user) : QString();
}

}  // namespace

bool AskForStartOptions(const std::string& app_name, std::filesystem::path& store, std::string& annotator) {
  const QString title = QString::fromStdString(app_name);
  if (store.empty()) {
    const QString file = QFileDialog::getOpenFileName(nullptr, title + QObject::tr(": open annotation store"),
                                                      QString(), QObject::tr("hoikit stores (*.hoidb);;All files (*)"));
    if (file.isEmpty()) return false;
    store = file.toStdString();
  }
  if (annotator.empty()) {
    bool ok = false;
    const QString name = QInputDialog::getText(nullptr, title, QObject::tr("Your name (recorded with every decision):"),
                                               QLineEdit::Normal, LoginName(), &ok)
                             .trimmed();
    if (!ok || name.isEmpty()) return false;
    annotator = name.toStdString();
  }
  return true;
}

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
    if (!window) return 0;
    window->show();
    // A window that could not open a sample says why in its status bar; else this generic line.
    if (!open_first(*window) && window->statusBar()->currentMessage().isEmpty())
      window->statusBar()->showMessage("no sample could be claimed");
    return app.exec();
  } catch (const std::exception& e) {
    std::cerr << name << ": " << e.what() << "\n";
    return 1;
  }
}

}  // namespace hoi::gui
