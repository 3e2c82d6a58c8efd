#pragma once
// How the apps open a store.

#include "hoi/store/annotation_store.h"

namespace hoi::gui {

// The options of every store connection of an app (the window's own, its prefetcher's and its
// queue scorer's): on a PostgreSQL store a statement runs at most 5 s, the server's answer is
// awaited at most 7 s (the statement timeout + 2 s), a connection at most 5 s; past them the
// operation fails with a message naming the server and the window goes on. The store URL's
// busy_timeout_ms, statement_timeout_ms, reply_timeout_ms and connect_timeout override them
// (schemas/README.md, "Timeouts of a PostgreSQL store").
store::OpenOptions WindowStoreOptions();

}  // namespace hoi::gui
