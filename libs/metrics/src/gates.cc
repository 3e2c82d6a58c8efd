#include "hoi/metrics/gates.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "hoi/core/error.h"
#include "hoi/metrics/statistics.h"

namespace hoi::metrics {

namespace {

struct Clause {
  std::string key, op;
  double number = 0;
};

// Disjunction of conjunctions.
using Expression = std::vector<std::vector<Clause>>;

bool IsOp(const std::string& s) { return s == "<" || s == "<=" || s == ">" || s == ">=" || s == "==" || s == "!="; }

// Splits "co2.mean>0.2" as well as "co2.mean > 0.2".
std::vector<std::string> Tokenize(const std::string& text) {
  std::vector<std::string> out;
  std::string cur;
  auto flush = [&] {
    if (!cur.empty()) out.push_back(cur);
    cur.clear();
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (std::isspace(static_cast<unsigned char>(c))) {
      flush();
    } else if (c == '<' || c == '>' || c == '=' || c == '!') {
      flush();
      std::string op(1, c);
      if (i + 1 < text.size() && text[i + 1] == '=') op += text[++i];
      out.push_back(op);
    } else {
      cur += c;
    }
  }
  flush();
  return out;
}

Expression Parse(const std::string& text) {
  const auto tokens = Tokenize(text);
  HOI_CHECK(!tokens.empty(), "--fail-if: empty expression");
  Expression expr(1);
  std::size_t i = 0;
  while (true) {
    HOI_CHECK(i + 2 < tokens.size(), "--fail-if '{}': expected KEY OP NUMBER at token {}", text, i + 1);
    Clause c;
    c.key = tokens[i];
    c.op = tokens[i + 1];
    HOI_CHECK(!IsOp(c.key), "--fail-if '{}': expected a key, got '{}'", text, c.key);
    HOI_CHECK(IsOp(c.op), "--fail-if '{}': '{}' is not an operator (< <= > >= == !=)", text, c.op);
    std::size_t used = 0;
    try {
      c.number = std::stod(tokens[i + 2], &used);
    } catch (const std::exception&) {
      used = 0;
    }
    HOI_CHECK(used == tokens[i + 2].size(), "--fail-if '{}': '{}' is not a number", text, tokens[i + 2]);
    expr.back().push_back(c);
    i += 3;
    if (i == tokens.size()) break;
    if (tokens[i] == "and") {
      ++i;
    } else if (tokens[i] == "or") {
      expr.emplace_back();
      ++i;
    } else {
      HOI_THROW("--fail-if '{}': expected 'and' or 'or', got '{}'", text, tokens[i]);
    }
  }
  return expr;
}

bool Compare(double v, const std::string& op, double n) {
  if (op == "<") return v < n;
  if (op == "<=") return v <= n;
  if (op == ">") return v > n;
  if (op == ">=") return v >= n;
  if (op == "==") return v == n;
  return v != n;
}

// Value of `key` ("metric.field" or "coverage") for one method; nullopt when absent.
std::optional<double> Lookup(const nlohmann::json& summary, const std::string& method, const std::string& key) {
  if (key == "coverage") {
    if (summary.contains("coverage") && summary["coverage"].contains(method) &&
        summary["coverage"][method].contains("fraction")) {
      return summary["coverage"][method]["fraction"].get<double>();
    }
    return std::nullopt;
  }
  if (key == "mssd_auc" || key == "mspd_auc") {
    if (summary.contains("bop") && summary["bop"].contains(method) && summary["bop"][method].contains(key)) {
      return summary["bop"][method][key].get<double>();
    }
    return std::nullopt;
  }
  const std::size_t dot = key.rfind('.');
  if (dot == std::string::npos) return std::nullopt;
  const std::string metric = key.substr(0, dot), field = key.substr(dot + 1);
  if (!summary.contains("methods") || !summary["methods"].contains(method)) return std::nullopt;
  const auto& m = summary["methods"][method];
  if (!m.contains(metric) || !m[metric].contains(field) || !m[metric][field].is_number()) return std::nullopt;
  return m[metric][field].get<double>();
}

std::vector<std::string> Methods(const nlohmann::json& summary) {
  std::vector<std::string> out;
  if (summary.contains("methods")) {
    for (const auto& [m, _] : summary["methods"].items()) out.push_back(m);
  }
  if (summary.contains("coverage")) {
    for (const auto& [m, _] : summary["coverage"].items()) {
      if (std::find(out.begin(), out.end(), m) == out.end()) out.push_back(m);
    }
  }
  return out;
}

}  // namespace

GateOutcome EvaluateFailIf(const std::string& expression, const nlohmann::json& summary) {
  const Expression expr = Parse(expression);
  std::vector<std::string> methods = Methods(summary);
  // Longest names first, so "gs+depth.co2.mean" is not read as method "gs".
  std::vector<std::string> by_length = methods;
  std::sort(by_length.begin(), by_length.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  auto qualified = [&](const std::string& key, std::string* method, std::string* rest) {
    for (const auto& m : by_length) {
      if (key.size() > m.size() + 1 && key.compare(0, m.size(), m) == 0 && key[m.size()] == '.') {
        *method = m;
        *rest = key.substr(m.size() + 1);
        return true;
      }
    }
    return false;
  };
  GateOutcome out;
  // A method-free expression is evaluated per method; a qualified key pins its clause to one.
  for (const auto& method : methods) {
    bool any_or = false;
    std::vector<std::string> lines;
    for (const auto& conj : expr) {
      bool all = true;
      std::vector<std::string> conj_lines;
      for (const auto& c : conj) {
        std::string m = method, key = c.key;
        qualified(c.key, &m, &key);
        const auto v = Lookup(summary, m, key);
        if (!v) {
          conj_lines.push_back(fmt::format("{}: {} is not in the summary (not computed?)", m, key));
          continue;  // an absent figure fails the gate (counts as holding)
        }
        const bool holds = Compare(*v, c.op, c.number);
        if (holds) {
          conj_lines.push_back(fmt::format("{}: {} = {:.6g} {} {:g}", m, key, *v, c.op, c.number));
        } else {
          all = false;
        }
      }
      if (all) {
        any_or = true;
        for (auto& l : conj_lines) lines.push_back(std::move(l));
      }
    }
    if (any_or) {
      out.failed = true;
      for (auto& l : lines) {
        if (std::find(out.lines.begin(), out.lines.end(), l) == out.lines.end()) out.lines.push_back(l);
      }
    }
  }
  if (methods.empty()) {
    out.failed = true;
    out.lines.push_back("the summary has no methods");
  }
  return out;
}

GateOutcome CompareToBaseline(const nlohmann::json& summary, const nlohmann::json& baseline, double tolerance) {
  HOI_CHECK(tolerance >= 0, "--tolerance must be >= 0, got {}", tolerance);
  HOI_CHECK(baseline.is_object() && baseline.contains("methods"),
            "baseline: not a hoi-eval summary.json (no \"methods\")");
  GateOutcome out;
  for (const auto& [method, metrics] : baseline["methods"].items()) {
    if (!summary.contains("methods") || !summary["methods"].contains(method)) {
      out.failed = true;
      out.lines.push_back(fmt::format("{}: in the baseline, not evaluated now", method));
      continue;
    }
    const auto& now = summary["methods"][method];
    for (const auto& [metric, b] : metrics.items()) {
      if (!b.contains("mean") || !b["mean"].is_number()) continue;
      const double base = b["mean"].get<double>();
      if (!now.contains(metric) || !now[metric].contains("mean")) {
        out.failed = true;
        out.lines.push_back(
            fmt::format("{}: {}.mean = {:.6g} in the baseline, not computed now", method, metric, base));
        continue;
      }
      const double cur = now[metric]["mean"].get<double>();
      const double worse = LowerIsBetter(metric) ? cur - base : base - cur;
      if (worse > tolerance * std::abs(base) + 1e-12) {
        out.failed = true;
        out.lines.push_back(fmt::format("{}: {}.mean = {:.6g}, baseline {:.6g} ({}{:.3g}%, tolerance {:g}%)", method,
                                        metric, cur, base, cur >= base ? "+" : "",
                                        base != 0 ? 100 * (cur - base) / std::abs(base) : INFINITY, 100 * tolerance));
      }
    }
  }
  if (baseline.contains("coverage") && summary.contains("coverage")) {
    for (const auto& [method, c] : baseline["coverage"].items()) {
      if (!summary["coverage"].contains(method)) continue;
      const double base = c.value("fraction", 0.0), cur = summary["coverage"][method].value("fraction", 0.0);
      if (cur < base - 1e-12) {
        out.failed = true;
        out.lines.push_back(fmt::format("{}: coverage = {:.4f}, baseline {:.4f}", method, cur, base));
      }
    }
  }
  return out;
}

}  // namespace hoi::metrics
