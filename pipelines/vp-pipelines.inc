# Shared by the ready pipelines (pipelines/*.sh; sourced, not run): running a gst-launch-1.0
# line, checking elements, making URIs.
#   VP_PRINT=1      print the pipeline instead of running it
#   GST_LAUNCH=...  the launcher (default gst-launch-1.0)

: "${GST_LAUNCH:=gst-launch-1.0}"

vp_usage () {
  echo "usage: $(basename "$0") $1" >&2
  exit 2
}

# vp_require ELEMENT…: exit 1 with a clear message when one is missing.
vp_require () {
  for e in "$@"; do
    if ! gst-inspect-1.0 --exists --atleast-version=0.0.0 "$e" 2>/dev/null; then
      case "$e" in
        vpfeatures|vpviterbi|vpgeodesic|vptrain|facetrack|facewarp)
          echo "$(basename "$0"): this build has no $e element yet" >&2 ;;
        *)
          echo "$(basename "$0"): GStreamer element '$e' is missing (gst-inspect-1.0 $e)" >&2 ;;
      esac
      exit 1
    fi
  done
}

# vp_streams FILE KIND…: exit 1 unless FILE has a stream of each KIND (audio, video), with
# "FILE has no sound track" / "FILE has no pictures" or the reason it cannot be read. A
# branch of a gst-launch line whose stream never comes would wait for it for ever. Only
# regular files, only with gst-discoverer-1.0 (gstreamer1.0-plugins-base-apps), and only
# when it could tell (no timeout, no missing plug-in); otherwise nothing is checked.
vp_streams () {
  f=$1; shift
  # regular files only: the discoverer would block on a FIFO, or eat what it carries
  [ -f "$f" ] || return 0
  command -v gst-discoverer-1.0 > /dev/null 2>&1 || return 0
  info=$(gst-discoverer-1.0 "$f" 2>&1) || return 0
  # a timeout or a missing plug-in tells nothing about the streams: leave it to the pipeline
  printf '%s\n' "$info" | grep -q "timed out\|Missing plugins" && return 0
  if printf '%s\n' "$info" | grep -q "^An error was encountered"; then
    why=$(printf '%s\n' "$info" | sed -n '/^An error was encountered/{n;s/^ *//;p;q}')
    echo "$(basename "$0"): cannot read $f: ${why:-not a media file}" >&2
    exit 1
  fi
  printf '%s\n' "$info" | grep -q "^Properties:" || return 0
  for k in "$@"; do
    printf '%s\n' "$info" | grep -Eq "^ *$k(\([a-z]*\))? #[0-9]+:" && continue
    case "$k" in
      audio) echo "$(basename "$0"): $f has no sound track" >&2 ;;
      *) echo "$(basename "$0"): $f has no pictures" >&2 ;;
    esac
    exit 1
  done
}

# vp_uri FILE [KIND…]: a file:// URI (files must exist and, with KINDs, hold those streams:
# vp_streams); URIs pass through unchecked.
vp_uri () {
  case "$1" in
    *://*) printf '%s' "$1" ;;
    *)
      [ -r "$1" ] || { echo "$(basename "$0"): cannot read $1" >&2; exit 1; }
      f=$1; shift
      vp_streams "$f" "$@"
      set -- "$f"
      case "$1" in
        /*) p="$1" ;;
        *) p="$(pwd)/$1" ;;
      esac
      printf 'file://%s' "$(printf '%s' "$p" | sed 's/%/%25/g; s/ /%20/g; s/"/%22/g')" ;;
  esac
}

# vp_run ARGS…: print the line, then run it (or only print with VP_PRINT=1).
vp_run () {
  echo "$GST_LAUNCH $*" >&2
  [ "${VP_PRINT:-0}" = 1 ] && exit 0
  # shellcheck disable=SC2068
  exec $GST_LAUNCH -q -e "$@"
}
