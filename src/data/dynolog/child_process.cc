#include "data/dynolog/child_process.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define MVEMCAL_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define MVEMCAL_ASAN 1
#endif
#ifdef MVEMCAL_ASAN
#include <sanitizer/common_interface_defs.h>
#endif

namespace mvemcal::dynolog {
namespace {

void Limit(int resource, rlim_t soft, rlim_t hard) {
  const rlimit r{soft, hard};
  setrlimit(resource, &r);
}

bool WriteAll(int fd, const char* data, size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    data += n;
    size -= static_cast<size_t>(n);
  }
  return true;
}

// The child's side: never returns.
[[noreturn]] void Child(const std::function<std::string()>& work, const ChildLimits& limits,
                        int out) {
  const int null = ::open("/dev/null", O_RDWR);
  if (null < 0) ::_exit(71);
  for (int fd : {STDIN_FILENO, STDOUT_FILENO, STDERR_FILENO}) ::dup2(null, fd);
  // The parent's other descriptors (a pipe to another child among them) are not held open.
  if (::dup2(out, 3) != 3) ::_exit(71);
  out = 3;
  ::close_range(4, ~0U, 0);
  for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT, SIGXCPU}) std::signal(sig, SIG_DFL);
  std::signal(SIGPIPE, SIG_IGN);
  Limit(RLIMIT_CORE, 0, 0);
  Limit(RLIMIT_CPU, limits.cpu_seconds, limits.cpu_seconds + 1);  // SIGXCPU, then SIGKILL
#ifdef MVEMCAL_ASAN
  // Its shadow memory reserves terabytes of address space: no RLIMIT_AS. A report on the
  // library's doings ends the child, and is not the report of a fuzzer's death callback
  // (a crash input written for what the parent handles).
  __sanitizer_set_death_callback(nullptr);
#else
  Limit(RLIMIT_AS, limits.address_space, limits.address_space);
#endif
  int status = 0;
  try {
    const std::string result = work();
    if (!WriteAll(out, result.data(), result.size())) status = 72;
  } catch (...) {
    status = 70;
  }
  ::_exit(status);
}

// Reads the child's output until it closes the pipe; false with `why` on a timeout or an
// output over the limit (the child is then killed).
bool ReadOutput(int fd, pid_t pid, const ChildLimits& limits, std::string* output,
                std::string* why) {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::seconds(limits.wall_seconds);
  char buffer[65536];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    pollfd p{fd, POLLIN, 0};
    const int ready = left.count() > 0 ? ::poll(&p, 1, static_cast<int>(left.count())) : 0;
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) {
      *why = ready == 0 ? "ran out of time"
                        : fmt::format("could not be waited for (poll: {})", std::strerror(errno));
      ::kill(pid, SIGKILL);
      return false;
    }
    const ssize_t n = ::read(fd, buffer, sizeof(buffer));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      *why = fmt::format("could not be waited for (read: {})", std::strerror(errno));
      ::kill(pid, SIGKILL);
      return false;
    }
    if (n == 0) return true;
    if (output->size() + static_cast<size_t>(n) > limits.max_output) {
      *why = "wrote more than its output limit";
      ::kill(pid, SIGKILL);
      return false;
    }
    output->append(buffer, static_cast<size_t>(n));
  }
}

// The child's end, as a reason; empty for a normal exit with status 0.
std::string Reap(pid_t pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR)
      return fmt::format("could not be waited for (waitpid: {})", std::strerror(errno));
  }
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    if (sig == SIGXCPU) return "ran out of time";
    return fmt::format("crashed (signal {})", sig);
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) != 0) {
    return fmt::format("ended with status {}", WEXITSTATUS(status));
  }
  return "";
}

}  // namespace

bool RunInChild(const std::function<std::string()>& work, const ChildLimits& limits,
                std::string* output, std::string* why) {
  output->clear();
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    *why = fmt::format("could not be started (pipe: {})", std::strerror(errno));
    return false;
  }
  const pid_t pid = ::fork();
  if (pid < 0) {
    *why = fmt::format("could not be started (fork: {})", std::strerror(errno));
    ::close(fds[0]);
    ::close(fds[1]);
    return false;
  }
  if (pid == 0) {
    ::close(fds[0]);
    Child(work, limits, fds[1]);
  }
  ::close(fds[1]);
  const bool read = ReadOutput(fds[0], pid, limits, output, why);
  ::close(fds[0]);
  const std::string end = Reap(pid);
  if (!read) return false;
  if (!end.empty()) *why = end;
  return end.empty();
}

}  // namespace mvemcal::dynolog
