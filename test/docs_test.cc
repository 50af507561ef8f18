// The docs name only commands and options that exist: every `skyfix ...` line in a code block of
// README.md and docs/*.md is checked against the command's own --help (its subcommand path and
// each --option), so a renamed flag or a removed command fails here, not on a reader.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "skyfix/test/kit/shell.h"

namespace skyfix {
namespace {

namespace fs = std::filesystem;
const fs::path kSource = SKYFIX_SOURCE_DIR;
const std::string kSkyfix = std::string(SKYFIX_BIN_DIR) + "/skyfix";

struct DocCommand {
  std::string where;  // file:line
  std::vector<std::string> words;
};

// Lines of fenced code blocks that run skyfix (as `skyfix`, `build/bin/skyfix` or `$(BUILD)/bin/skyfix`).
std::vector<DocCommand> doc_commands() {
  std::vector<fs::path> files{kSource / "README.md", kSource / "configs" / "README.md"};
  for (const auto& e : fs::directory_iterator(kSource / "docs"))
    if (e.path().extension() == ".md") files.push_back(e.path());
  std::vector<DocCommand> out;
  for (const auto& f : files) {
    std::ifstream in(f);
    bool code = false;
    int n = 0;
    for (std::string line; std::getline(in, line);) {
      ++n;
      if (line.rfind("```", 0) == 0) {
        code = !code;
        continue;
      }
      if (!code) continue;
      std::istringstream words(line.substr(0, line.find('#')));
      std::vector<std::string> w;
      for (std::string x; words >> x;) w.push_back(x);
      if (w.empty()) continue;
      const std::string& first = w[0];
      const bool skyfix = first == "skyfix" || (first.size() > 7 && first.compare(first.size() - 7, 7, "/skyfix") == 0);
      if (!skyfix) continue;
      out.push_back({fs::relative(f, kSource).string() + ":" + std::to_string(n), {w.begin() + 1, w.end()}});
    }
  }
  return out;
}

std::map<std::string, std::string> help_cache;
const std::string& help(const std::string& path) {  // "": skyfix's own
  auto it = help_cache.find(path);
  if (it != help_cache.end()) return it->second;
  const testing::ShellResult r = testing::run_shell(kSkyfix + " " + path + " --help");
  return help_cache[path] = r.code == 0 ? r.output : std::string();
}

// The subcommands a --help lists.
std::set<std::string> subcommands(const std::string& text) {
  std::set<std::string> out;
  std::istringstream in(text);
  bool in_list = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("Subcommands:", 0) == 0) {
      in_list = true;
      continue;
    }
    if (in_list && line.rfind("  ", 0) != 0) in_list = false;
    if (in_list) {
      std::istringstream w(line);
      std::string name;
      w >> name;
      out.insert(name);
    }
  }
  return out;
}

}  // namespace

TEST(Docs, EverySkyfixCommandInTheDocsExistsWithItsOptions) {
  const auto commands = doc_commands();
  ASSERT_GT(commands.size(), 30u);
  for (const auto& c : commands) {
    ASSERT_FALSE(c.words.empty()) << c.where;
    // The subcommand path: words while the last --help lists them as subcommands.
    std::string path = c.words[0];
    if (path.rfind("-", 0) == 0) continue;  // skyfix --version, --help
    EXPECT_TRUE(subcommands(help("")).count(path)) << c.where << ": `skyfix " << path << "` is not a command";
    std::size_t k = 1;
    while (k < c.words.size() && subcommands(help(path)).count(c.words[k])) path += " " + c.words[k++];
    const std::string& h = help(path);
    for (; k < c.words.size(); ++k) {
      std::string w = c.words[k];
      if (w.rfind("--", 0) != 0 || w == "--") continue;
      w = w.substr(0, w.find('='));
      EXPECT_NE(h.find(w), std::string::npos) << c.where << ": `skyfix " << path << "` has no option " << w;
    }
  }
}

}  // namespace skyfix
