# Shell helpers of the board's stage scripts (sourced): result lines and files sent to the host.

# step NAME COMMAND...: runs COMMAND and reports "@@RESULT NAME pass" or "... fail (exit N)".
step() {
  name=$1
  shift
  echo "@@STEP $name"
  if "$@"; then
    echo "@@RESULT $name pass"
  else
    echo "@@RESULT $name fail (exit $?)"
    return 1
  fi
}

# sendFile PATH NAME: copies a text file to the host over the console, one "@@FILE NAME " line
# per line, then "@@FILE-END NAME BYTES" so the host can tell it arrived whole.
sendFile() {
  sed "s/^/@@FILE $2 /" "$1"
  echo "@@FILE-END $2 $(wc -c <"$1")"
}

# report PID: syclopd's latency and memory report (SIGUSR1), given a second to be written.
report() {
  kill -USR1 "$1" 2>/dev/null || true
  sleep 1
}

# stopStep NAME PID: SIGTERM to PID (syclopd sends its Stopping group and exits 0), waited for as
# step NAME.
stopStep() {
  kill -TERM "$2" 2>/dev/null || true
  step "$1" wait "$2"
}
