#include "postgres_server.h"

#include <fcntl.h>
#include <pwd.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <pqxx/pqxx>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <thread>

namespace palpa::test {

namespace {

// The socket's name only: with no TCP listener, the port just names the socket file in the
// private folder, so any number will do and none can be taken.
constexpr int kPort = 54329;

std::filesystem::path findBinaries() {
  namespace fs = std::filesystem;
  if (const char* bin = std::getenv("PALPA_PG_BIN"); bin != nullptr && *bin != '\0') {
    if (!fs::exists(fs::path(bin) / "initdb") || !fs::exists(fs::path(bin) / "pg_ctl")) {
      throw std::runtime_error(std::string("PostgresServer: PALPA_PG_BIN is ") + bin +
                               ", which has no initdb and pg_ctl");
    }
    return bin;
  }
  std::vector<fs::path> found;
  std::error_code error;
  for (const fs::directory_entry& entry : fs::directory_iterator("/usr/lib/postgresql", error)) {
    if (fs::exists(entry.path() / "bin" / "initdb") &&
        fs::exists(entry.path() / "bin" / "pg_ctl")) {
      found.push_back(entry.path() / "bin");
    }
  }
  if (found.empty()) {
    throw std::runtime_error(
        "PostgresServer: no PostgreSQL server binaries (initdb, pg_ctl) in "
        "/usr/lib/postgresql/*/bin nor PALPA_PG_BIN; install the `postgresql` package "
        "(scripts/run build does)");
  }
  // The newest version: the folders are named by the major version.
  std::sort(found.begin(), found.end(), [](const fs::path& a, const fs::path& b) {
    return std::atoi(a.parent_path().filename().c_str()) <
           std::atoi(b.parent_path().filename().c_str());
  });
  return found.back();
}

std::string readFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

PostgresServer::PostgresServer() : m_bin(findBinaries()) {
  std::string pattern = (std::filesystem::temp_directory_path() / "palpa-pg-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) {
    throw std::system_error(errno, std::generic_category(), "PostgresServer: mkdtemp");
  }
  m_folder = pattern;
  if (geteuid() == 0) {
    const passwd* postgres = getpwnam("postgres");
    if (postgres == nullptr) {
      std::filesystem::remove_all(m_folder);
      throw std::runtime_error(
          "PostgresServer: running as root, and there is no `postgres` user to run initdb "
          "and the server as (they refuse root)");
    }
    if (chown(m_folder.c_str(), postgres->pw_uid, postgres->pw_gid) != 0) {
      const int error = errno;
      std::filesystem::remove_all(m_folder);
      throw std::system_error(error, std::generic_category(), "PostgresServer: chown");
    }
    m_asPostgresUser = true;
  }
  try {
    // UTF-8 and the C locale, so text compares and round-trips the same on every machine.
    run("initdb",
        {"-D", (m_folder / "data").string(), "-A", "trust", "-U", "postgres", "-E", "UTF8",
         "--locale=C", "-N"},
        "initdb");
    start();
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove_all(m_folder, ignored);
    throw;
  }
}

PostgresServer::~PostgresServer() {
  if (m_running) {
    try {
      run("pg_ctl", {"-D", (m_folder / "data").string(), "-m", "immediate", "-w", "stop"},
          "pg_ctl stop");
    } catch (...) {  // a destructor must not throw; the folder goes all the same
    }
  }
  std::error_code ignored;
  std::filesystem::remove_all(m_folder, ignored);
}

std::string PostgresServer::url(const std::string& database, const std::string& user) const {
  return "postgresql:///" + database + "?host=" + m_folder.string() +
         "&port=" + std::to_string(kPort) + "&user=" + user;
}

void PostgresServer::start() {
  if (m_running) return;
  // listen_addresses='': the Unix socket only. fsync off: a test's cluster is thrown away.
  const std::string options = "-c listen_addresses='' -c unix_socket_directories='" +
                              m_folder.string() + "' -p " + std::to_string(kPort) +
                              " -c fsync=off -c full_page_writes=off -c synchronous_commit=off";
  // -w: pg_ctl returns once the server accepts connections (or fails to start).
  run("pg_ctl",
      {"-D", (m_folder / "data").string(), "-l", (m_folder / "server.log").string(), "-o", options,
       "-w", "-t", "60", "start"},
      "pg_ctl start");
  m_running = true;
}

void PostgresServer::stop() {
  if (!m_running) return;
  run("pg_ctl", {"-D", (m_folder / "data").string(), "-m", "fast", "-w", "-t", "60", "stop"},
      "pg_ctl stop");
  m_running = false;
}

void PostgresServer::run(const std::string& program, const std::vector<std::string>& arguments,
                         const std::string& what) const {
  const std::filesystem::path output = m_folder / (program + ".out");
  std::vector<std::string> command;
  if (m_asPostgresUser) command = {"runuser", "-u", "postgres", "--"};
  command.push_back((m_bin / program).string());
  command.insert(command.end(), arguments.begin(), arguments.end());
  std::vector<char*> argv;
  for (std::string& word : command) argv.push_back(word.data());
  argv.push_back(nullptr);

  const pid_t pid = fork();
  if (pid < 0) throw std::system_error(errno, std::generic_category(), "PostgresServer: fork");
  if (pid == 0) {
    // The child: in the folder (the postgres user may not read the test's own directory),
    // its output into a file the error message quotes.
    const int fd = open(output.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    if (chdir(m_folder.c_str()) != 0) _exit(126);
    execvp(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::system_error(errno, std::generic_category(), "waitpid");
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::string message = "PostgresServer: " + what + " failed (" +
                          (WIFEXITED(status) ? "exit status " + std::to_string(WEXITSTATUS(status))
                                             : std::string("killed")) +
                          "): " + readFile(output);
    const std::string log = readFile(m_folder / "server.log");
    if (!log.empty()) message += "\nserver log:\n" + log;
    throw std::runtime_error(message);
  }
}

bool PostgresServer::waitForActiveQuery(const std::string& prefix) const {
  pqxx::connection watcher(url());
  for (int k = 0; k < 3000; ++k) {
    pqxx::nontransaction n(watcher);
    if (!n.exec_params("SELECT 1 FROM pg_stat_activity WHERE state = 'active' AND "
                       "starts_with(query, $1)",
                       prefix)
             .empty()) {
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return false;
}

}  // namespace palpa::test
