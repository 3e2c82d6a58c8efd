#!/usr/bin/env bash
# A throw-away PostgreSQL cluster for the tests and benchmarks, from Debian's server binaries.
#
#   postgres-test-cluster.sh start STATE_DIR   initdb into a fresh temporary directory and start
#                                              the server on a loopback port and a UNIX socket in
#                                              that directory (trust authentication, superuser
#                                              "hoi", no fsync: nothing here must survive a crash)
#   postgres-test-cluster.sh stop STATE_DIR    stop it and delete its directory
#
# start writes STATE_DIR/port and STATE_DIR/dir (a database DB is then
# postgresql://hoi@127.0.0.1:PORT/DB, or postgresql:///DB?host=DIR&port=PORT&user=hoi); where the server binaries are
# absent it writes STATE_DIR/skip with the reason instead and succeeds (the tests then skip with
# that message; scripts/setup.sh installs the package `postgresql`). PostgreSQL refuses to run
# as root: as root the server runs as $HOI_PG_USER (default: nobody) through setpriv.
set -euo pipefail

action=${1:-}
state=${2:-}
if [ -z "$action" ] || [ -z "$state" ]; then
  echo "usage: $0 start|stop STATE_DIR" >&2
  exit 2
fi

bindir=""
for d in $(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V -r); do
  if [ -x "$d/initdb" ] && [ -x "$d/pg_ctl" ]; then bindir=$d; break; fi
done
if [ -z "$bindir" ] && command -v initdb >/dev/null && command -v pg_ctl >/dev/null; then
  bindir=$(dirname "$(readlink -f "$(command -v initdb)")")
fi

as_user=()
if [ "$(id -u)" -eq 0 ]; then
  user=${HOI_PG_USER:-nobody}
  as_user=(setpriv --reuid="$(id -u "$user")" --regid="$(id -g "$user")" --clear-groups --)
fi

# Stops the cluster STATE_DIR names (if any) and deletes its directory and STATE_DIR.
stop_cluster() {
  if [ -f "$state/dir" ]; then
    dir=$(cat "$state/dir")
    if [ -n "$bindir" ] && [ -d "$dir/data" ]; then
      "${as_user[@]}" "$bindir/pg_ctl" -D "$dir/data" -m immediate -w -t 30 stop > /dev/null 2>&1 || true
    fi
    case "$dir" in /tmp/hoi-pg-*) rm -rf "$dir" ;; esac
  fi
  rm -rf "$state"
}

case "$action" in
  start)
    # A cluster still started for this state (a start run twice, e.g. by `ctest --repeat`,
    # which repeats the fixture's start too) is stopped, not orphaned.
    stop_cluster
    mkdir -p "$state"
    if [ -z "$bindir" ]; then
      echo "PostgreSQL server binaries (initdb, pg_ctl) not found under /usr/lib/postgresql/*/bin or on PATH;" \
           "install the Debian package postgresql (scripts/setup.sh does)" > "$state/skip"
      cat "$state/skip"
      exit 0
    fi
    dir=$(mktemp -d /tmp/hoi-pg-XXXXXX)
    echo "$dir" > "$state/dir"
    if [ "$(id -u)" -eq 0 ]; then chown "$(id -u "${HOI_PG_USER:-nobody}"):$(id -g "${HOI_PG_USER:-nobody}")" "$dir"; fi
    "${as_user[@]}" "$bindir/initdb" -D "$dir/data" -U hoi --auth=trust --no-locale -E UTF8 --no-sync \
      > "$dir/initdb.log" 2>&1 || { cat "$dir/initdb.log" >&2; exit 1; }
    started=""
    for port in $(shuf -i 20000-60000 -n 20); do
      if (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null; then continue; fi  # taken
      if "${as_user[@]}" "$bindir/pg_ctl" -D "$dir/data" -l "$dir/server.log" -w -t 60 -o \
          "-c listen_addresses=127.0.0.1 -p $port -k $dir -c fsync=off -c synchronous_commit=off -c full_page_writes=off -c max_connections=200" \
          start > "$dir/pg_ctl.log" 2>&1; then
        started=$port
        break
      fi
    done
    if [ -z "$started" ]; then
      echo "postgres-test-cluster: the server did not start:" >&2
      cat "$dir/pg_ctl.log" "$dir/server.log" >&2 || true
      exit 1
    fi
    echo "$started" > "$state/port"
    echo "postgres-test-cluster: PostgreSQL $("$bindir/pg_ctl" --version | awk '{print $3}') on 127.0.0.1:$started and $dir"
    ;;
  stop)
    stop_cluster
    ;;
  *)
    echo "usage: $0 start|stop STATE_DIR" >&2
    exit 2
    ;;
esac
