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
  sigset_t xcpu;
  sigemptyset(&xcpu);
  sigaddset(&xcpu, SIGXCPU);
  ::sigprocmask(SIG_UNBLOCK, &xcpu, nullptr);  // a parent's thread may have it blocked
  Limit(RLIMIT_CORE, 0, 0);
  // SIGXCPU at the soft limit, SIGKILL a second later where `work` ignores or blocks it.
  Limit(RLIMIT_CPU, limits.cpu_seconds, limits.cpu_seconds + 1);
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
                std::string* why, const std::function<void(std::string_view)>& on_read) {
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
    if (on_read) on_read(std::string_view(buffer, static_cast<size_t>(n)));
  }
}

// The child, from its fork to its end: on every way out of RunInChild (an exception from
// the reading among them) its pipe is closed and it is killed and reaped, never left blocked
// in a write to a pipe no one reads.
class ChildGuard {
 public:
  ChildGuard(pid_t pid, int fd) : pid_(pid), fd_(fd) {}
  ~ChildGuard() {
    Close();
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      Wait(nullptr);
    }
  }
  ChildGuard(const ChildGuard&) = delete;
  ChildGuard& operator=(const ChildGuard&) = delete;

  void Close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  // Waits for the child's end: its status and CPU time, or false with errno set.
  bool Wait(int* status, rusage* usage = nullptr) {
    int s = 0;
    rusage u{};
    while (::wait4(pid_, &s, 0, &u) < 0) {
      if (errno != EINTR) return false;
    }
    pid_ = -1;
    if (status != nullptr) *status = s;
    if (usage != nullptr) *usage = u;
    return true;
  }

 private:
  pid_t pid_;
  int fd_;
};

double Seconds(const timeval& t) {
  return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
}

// The child's end, as a reason; empty for a normal exit with status 0. A SIGKILL after the
// child used its CPU seconds is RLIMIT_CPU's hard limit (SIGXCPU ignored or blocked).
std::string Reap(ChildGuard* child, const ChildLimits& limits) {
  int status = 0;
  rusage usage{};
  if (!child->Wait(&status, &usage)) {
    return fmt::format("could not be waited for (waitpid: {})", std::strerror(errno));
  }
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    const double cpu = Seconds(usage.ru_utime) + Seconds(usage.ru_stime);
    if (sig == SIGXCPU || (sig == SIGKILL && cpu >= static_cast<double>(limits.cpu_seconds))) {
      return "ran out of time";
    }
    return fmt::format("crashed (signal {})", sig);
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) != 0) {
    return fmt::format("ended with status {}", WEXITSTATUS(status));
  }
  return "";
}

}  // namespace

bool RunInChild(const std::function<std::string()>& work, const ChildLimits& limits,
                std::string* output, std::string* why,
                const std::function<void(std::string_view)>& on_read) {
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
  ChildGuard child(pid, fds[0]);
  const bool read = ReadOutput(fds[0], pid, limits, output, why, on_read);
  child.Close();
  const std::string end = Reap(&child, limits);
  if (!read) return false;
  if (!end.empty()) *why = end;
  return end.empty();
}

}  // namespace mvemcal::dynolog
