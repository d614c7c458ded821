# Sourced by the harness commands: runs scripts/setup (installs missing Debian packages,
# python3 among them, and builds) unless --no-setup is among the arguments, then runs the
# named harness module with Debian's python3.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
setup=1
for a in "$@"; do
  if [[ "$a" == "--no-setup" || "$a" == "--help" || "$a" == "-h" ]]; then setup=0; fi
done
if ((setup)); then
  "$here/setup"
  set -- "$@" --no-setup
fi
export PYTHONPATH="$here${PYTHONPATH:+:$PYTHONPATH}"
exec /usr/bin/python3 -c "import sys; from harness.$OFFSITE_HARNESS_MODULE import main; sys.exit(main())" "$@"
