#include "process.h"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>

#include "kiln/mesh/error.h"

namespace kiln::detail {

namespace fs = std::filesystem;

int run_process(const fs::path& exe, const std::vector<std::string>& args, const fs::path& cwd, const fs::path& out,
                const fs::path& err) {
  std::vector<std::string> words;
  words.push_back(exe.string());
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  const std::string exe_s = exe.string(), cwd_s = cwd.string();
  int fo = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  // One file for both: one descriptor, so the two streams do not overwrite each other.
  int fe = err == out ? ::dup(fo) : ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  int fi = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  if (fo < 0 || fe < 0 || fi < 0) {
    for (int f : {fo, fe, fi})
      if (f >= 0) ::close(f);
    throw Error(out.parent_path().string() + ": cannot create the command's output files");
  }
  pid_t pid = ::fork();
  if (pid == 0) {
    // Only async-signal-safe calls between fork and exec.
    ::dup2(fi, 0);
    ::dup2(fo, 1);
    ::dup2(fe, 2);
    if (::chdir(cwd_s.c_str()) != 0) ::_exit(126);
    ::execv(exe_s.c_str(), argv.data());
    ::_exit(127);
  }
  ::close(fo);
  ::close(fe);
  ::close(fi);
  if (pid < 0) throw Error(exe_s + ": cannot start: fork failed");
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return 127;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace kiln::detail
