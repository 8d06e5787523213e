#!/bin/sh
# One output writer: every file the program writes goes through write_file_atomic
# (core/util/io.cpp: a random temporary opened O_CREAT|O_EXCL|O_NOFOLLOW, fsync'd, renamed over the
# target, a special file never replaced). This lists every other place that opens a file for
# writing in the sources and fails on any but the known ones:
#   core/util/io.cpp        write_file_atomic itself, and DirLock's lock file
#   app/cli/cmd_agents.cpp  an experiment trial's log: the child's stderr, a stream, not a result
#                           (opened "w", or "a" when the trial is resumed)
cd "${1:-.}" || exit 2
found=$(grep -rnE 'std::ofstream|std::fstream|fopen[[:space:]]*[(]|freopen[[:space:]]*[(]|O_WRONLY|O_RDWR|O_CREAT|creat[[:space:]]*[(]' \
  core app agents render python/src | grep -v '^core/util/io.cpp:' |
  grep -v '^app/cli/cmd_agents.cpp:.*freopen(log.c_str(), mode, stderr)')
if [ -n "$found" ]; then
  echo "files opened for writing outside write_file_atomic:"
  echo "$found"
  exit 1
fi
echo "one writer: only write_file_atomic (core/util/io.cpp) writes files"
