#pragma once
// The command line of every akf-ilc program: one getopt loop, one way to read numbers and the DDS
// domain, one way to fail. A bad command line prints the program's name, what is wrong and the
// usage text, and exits with status 2 (the same status as a bad configuration file).

#include <functional>
#include <getopt.h>
#include <initializer_list>
#include <string>

namespace akfilc::apps {

/// Where the DDS tools (akf-ilc-monitor, akf-ilc-ctl) look: --domain, --dds-config, --machine.
struct DdsTarget {
  int domain = 0;
  std::string dds_config;  ///< empty: Cyclone's defaults (which honour CYCLONEDDS_URI)
  std::string machine;     ///< empty: not named
};

/// The DDS settings akf-ilcd runs with when nothing says otherwise, so that the tools meet it
/// without options: for a program of the build tree, the repository's config/dds/loopback.xml
/// (config/default.yaml names it); for an installed one, SYSCONFDIR/akf-ilc/dds/loopback.xml
/// (the installed akf-ilcd.yaml names it). Empty when that file does not exist.
std::string default_dds_config();

/// Their entries for a getopt_long table, handled by Cli::dds_option.
enum : int { kDomainOption = 900, kDdsConfigOption, kMachineOption };
inline constexpr option kDdsOptions[] = {
    {"domain", required_argument, nullptr, kDomainOption},
    {"dds-config", required_argument, nullptr, kDdsConfigOption},
    {"machine", required_argument, nullptr, kMachineOption}};

/// The code of "--version" in the tables long_options builds.
inline constexpr int kVersionOption = 990;

/// The project's version (CMake's PROJECT_VERSION) and the git revision built from ("unknown"
/// outside a git checkout).
const char* version();
const char* git_revision();

/// One option of a program's own: its long name, the code on_option is called with, and getopt's
/// required_argument or no_argument. "--help" and "--version" are not listed: every program has
/// them.
struct Option {
  constexpr Option(const char* long_name, int option_code, int argument = required_argument)
      : name(long_name), code(option_code), has_arg(argument) {}
  const char* name;
  int code;
  int has_arg;
};

class Cli {
 public:
  using OnOption = std::function<void(int, const char*)>;

  Cli(const char* program, const char* usage) : program_(program), usage_(usage) {}

  [[noreturn]] void usage_error(const std::string& what) const;

  /// getopt_long over argv, `on_option(code, optarg)` for each option in order. The option named
  /// "help" prints the usage and exits 0, "version" the version; an unknown option or a missing
  /// argument is a usage error. Returns the index of the first operand.
  int options(int argc, char** argv, const option* longopts, const OnOption& on_option,
              const char* shortopts = "") const;
  /// The same over `own`, "--help" (code 'h', so that a short -h may share it) and "--version".
  int options(int argc, char** argv, std::initializer_list<Option> own, const OnOption& on_option,
              const char* shortopts = "") const;
  /// The same with kDdsOptions first, read into `target` by dds_option; on_option gets the rest.
  /// Without --dds-config and CYCLONEDDS_URI, target.dds_config is default_dds_config();
  /// `--dds-config ''` asks for Cyclone's own defaults.
  int dds_options(int argc, char** argv, DdsTarget& target, std::initializer_list<Option> own,
                  const OnOption& on_option, const char* shortopts = "") const;

  /// A whole number in [lo, hi] (`base` as strtol's: 0 also takes 0x...), else a usage error.
  long whole(const char* s, const char* what, long lo, long hi, int base = 10) const;
  /// A number in [lo, hi], else a usage error.
  double number(const char* s, const char* what, double lo, double hi) const;
  /// A DDS domain id (0..232, as Cyclone takes it), else a usage error.
  int domain(const char* s) const;
  /// If `code` is one of kDdsOptions: its argument into `t` (a usage error if bad), and true.
  bool dds_option(int code, const char* arg, DdsTarget& t) const;

  const char* program() const { return program_; }
  /// "PROGRAM (akf-ilc) VERSION" and the git revision, on stdout.
  void print_version() const;

 private:
  const char* program_;
  const char* usage_;
};

/// The whole of `s` as a number (strtol/strtod with nothing left over and no overflow), or false.
bool parse_whole(const char* s, long& out, int base = 10);
bool parse_number(const char* s, double& out);

}  // namespace akfilc::apps
