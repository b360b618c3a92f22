#include "cli.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <span>
#include <vector>

#include "akfilc_version.hpp"

namespace akfilc::apps {

namespace {

/// A getopt_long table: `first`, then `own`, then "--help" and the terminating row.
std::vector<option> long_options(std::span<const option> first, std::initializer_list<Option> own) {
  std::vector<option> table(first.begin(), first.end());
  for (const Option& o : own) table.push_back({o.name, o.has_arg, nullptr, o.code});
  table.push_back({"help", no_argument, nullptr, 'h'});
  table.push_back({"version", no_argument, nullptr, kVersionOption});
  table.push_back({nullptr, 0, nullptr, 0});
  return table;
}

}  // namespace

const char* version() {
  return AKFILC_PROJECT_VERSION;
}
const char* git_revision() {
  return AKFILC_GIT_REVISION;
}

void Cli::print_version() const {
  // GNU's layout, which help2man reads for the man page's header.
  std::cout << program_ << " (akf-ilc) " << version() << "\n"
            << "built from git revision " << git_revision() << "\n";
}

void Cli::usage_error(const std::string& what) const {
  std::cerr << program_ << ": " << what << "\n" << usage_;
  std::exit(2);
}

int Cli::options(int argc, char** argv, const option* longopts, const OnOption& on_option,
                 const char* shortopts) const {
  int help = -1, version = -1;
  for (const option* o = longopts; o->name != nullptr; ++o) {
    if (std::strcmp(o->name, "help") == 0) help = o->val;
    if (std::strcmp(o->name, "version") == 0) version = o->val;
  }
  opterr = 0;
  int c = 0;
  while ((c = getopt_long(argc, argv, shortopts, longopts, nullptr)) != -1) {
    if (c == help) {
      std::cout << usage_;
      std::exit(0);
    }
    if (c == version) {
      print_version();
      std::exit(0);
    }
    if (c == '?' || c == ':')
      usage_error(std::string("unknown or incomplete option '") + argv[optind - 1] + "'");
    on_option(c, optarg);
  }
  return optind;
}

int Cli::options(int argc, char** argv, std::initializer_list<Option> own,
                 const OnOption& on_option, const char* shortopts) const {
  return options(argc, argv, long_options({}, own).data(), on_option, shortopts);
}

std::string default_dds_config() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::weakly_canonical("/proc/self/exe", ec);
  const fs::path tree = fs::weakly_canonical(AKFILC_BUILD_TREE, ec);
  const auto [t, e] = std::mismatch(tree.begin(), tree.end(), exe.begin(), exe.end());
  const bool in_tree = !tree.empty() && t == tree.end();
  const fs::path file = in_tree ? AKFILC_SOURCE_DDS_CONFIG : AKFILC_INSTALLED_DDS_CONFIG;
  return fs::is_regular_file(file, ec) ? file.string() : std::string();
}

int Cli::dds_options(int argc, char** argv, DdsTarget& target, std::initializer_list<Option> own,
                     const OnOption& on_option, const char* shortopts) const {
  bool config_given = false;
  const auto on_any = [&](int code, const char* arg) {
    config_given = config_given || code == kDdsConfigOption;
    if (!dds_option(code, arg, target)) on_option(code, arg);
  };
  const int first = options(argc, argv, long_options(kDdsOptions, own).data(), on_any, shortopts);
  const char* uri = std::getenv("CYCLONEDDS_URI");
  if (!config_given && (uri == nullptr || *uri == '\0')) target.dds_config = default_dds_config();
  return first;
}

bool parse_whole(const char* s, long& out, int base) {
  char* end = nullptr;
  errno = 0;
  out = std::strtol(s, &end, base);
  return errno == 0 && end != s && *end == '\0';
}

bool parse_number(const char* s, double& out) {
  char* end = nullptr;
  out = std::strtod(s, &end);
  return end != s && *end == '\0';
}

long Cli::whole(const char* s, const char* what, long lo, long hi, int base) const {
  long v = 0;
  if (!parse_whole(s, v, base) || v < lo || v > hi) {
    usage_error(std::string(what) + ": expected a whole number in [" + std::to_string(lo) + ", " +
                std::to_string(hi) + "], got '" + s + "'");
  }
  return v;
}

double Cli::number(const char* s, const char* what, double lo, double hi) const {
  double v = 0.0;
  if (!parse_number(s, v) || !(v >= lo && v <= hi)) {
    usage_error(std::string(what) + ": expected a number in [" + std::to_string(lo) + ", " +
                std::to_string(hi) + "], got '" + s + "'");
  }
  return v;
}

int Cli::domain(const char* s) const {
  long v = 0;
  if (!parse_whole(s, v) || v < 0 || v > 232)
    usage_error(std::string("--domain: expected 0..232, got '") + s + "'");
  return static_cast<int>(v);
}

bool Cli::dds_option(int code, const char* arg, DdsTarget& t) const {
  switch (code) {
    case kDomainOption:
      t.domain = domain(arg);
      return true;
    case kDdsConfigOption:
      t.dds_config = arg;
      return true;
    case kMachineOption:
      t.machine = arg;
      if (t.machine.empty()) usage_error("--machine: expected a machine id");
      return true;
    default:
      return false;
  }
}

}  // namespace akfilc::apps
