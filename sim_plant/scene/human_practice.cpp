#include "human_practice.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

namespace varimp {

namespace {
const char *const kHeader = "progress,F_x_N,F_y_N";

// the node interval [j, j + 1] holding g and the weight of node j + 1 in it
void bracket(const std::vector<double> &g_nodes, double g, size_t &j, double &w)
{
    if (g <= g_nodes.front()) {
        j = 0;
        w = 0.0;
        return;
    }
    if (g >= g_nodes.back()) {
        j = g_nodes.size() - 2;
        w = 1.0;
        return;
    }
    j = static_cast<size_t>(std::upper_bound(g_nodes.begin(), g_nodes.end(), g) - g_nodes.begin()) - 1;
    w = (g - g_nodes[j]) / (g_nodes[j + 1] - g_nodes[j]);
}

bool number(const std::string &s, double &v)
{
    char *end = nullptr;
    errno = 0;
    v = std::strtod(s.c_str(), &end);
    return !s.empty() && end && *end == '\0' && errno == 0 && std::isfinite(v);
}
}  // namespace

Eigen::Vector2d FeedforwardProfile::at(double g) const
{
    if (progress.empty()) return Eigen::Vector2d::Zero();
    if (progress.size() == 1) return F_N[0];
    size_t j;
    double w;
    bracket(progress, g, j, w);
    return (1.0 - w) * F_N[j] + w * F_N[j + 1];
}

FeedforwardProfile zero_profile(int passes, int nodes_per_pass)
{
    FeedforwardProfile p;
    const int n = passes * nodes_per_pass;
    for (int j = 0; j <= n; ++j) {
        p.progress.push_back(static_cast<double>(j) / nodes_per_pass);
        p.F_N.push_back(Eigen::Vector2d::Zero());
    }
    return p;
}

bool load_profile(const std::string &path, int passes, double max_force_N, FeedforwardProfile &out, std::string &error)
{
    std::ifstream f(path);
    if (!f) {
        error = path + ": cannot open the feedforward profile";
        return false;
    }
    FeedforwardProfile p;
    std::string line;
    int n = 0;
    if (!std::getline(f, line) || line != kHeader) {
        error = path + ":1: the header must be \"" + std::string(kHeader) + "\"";
        return false;
    }
    for (n = 2; std::getline(f, line); ++n) {
        if (line.empty()) continue;
        std::stringstream ss(line);
        std::string cell;
        double v[3];
        int c = 0;
        for (; c < 4 && std::getline(ss, cell, ','); ++c)
            if (c == 3 || !number(cell, v[c])) {
                error = path + ":" + std::to_string(n) + ": " +
                        (c == 3 ? "more than 3 fields"
                                : "field " + std::to_string(c + 1) + " is not a finite number: \"" + cell + "\"");
                return false;
            }
        if (c != 3) {
            error = path + ":" + std::to_string(n) + ": 3 fields expected (progress, F_x_N, F_y_N)";
            return false;
        }
        if (!p.progress.empty() && !(v[0] > p.progress.back())) {
            error = path + ":" + std::to_string(n) + ": progress must increase from row to row";
            return false;
        }
        if (std::hypot(v[1], v[2]) > max_force_N) {
            error = path + ":" + std::to_string(n) + ": |F| above human.max_force_N (" + std::to_string(max_force_N) +
                    " N)";
            return false;
        }
        p.progress.push_back(v[0]);
        p.F_N.emplace_back(v[1], v[2]);
    }
    if (p.progress.size() < 2 || p.progress.front() != 0.0 || std::fabs(p.progress.back() - passes) > 1e-9) {
        error = path + ": the profile must run from progress 0 to " + std::to_string(passes) +
                " (the scene's human.iterations), in at least 2 rows";
        return false;
    }
    out = p;
    return true;
}

bool write_profile(const std::string &path, const FeedforwardProfile &p, std::string &error)
{
    const std::string tmp = path + ".tmp";
    FILE *f = std::fopen(tmp.c_str(), "w");
    if (!f) {
        error = tmp + ": " + std::strerror(errno);
        return false;
    }
    std::fprintf(f, "%s\n", kHeader);
    for (size_t j = 0; j < p.progress.size(); ++j)
        std::fprintf(f, "%.17g,%.17g,%.17g\n", p.progress[j], p.F_N[j][0], p.F_N[j][1]);
    const bool ok = std::fflush(f) == 0 && !std::ferror(f);
    if (std::fclose(f) != 0 || !ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
        error = path + ": " + std::strerror(errno);
        std::remove(tmp.c_str());
        return false;
    }
    return true;
}

PracticeTrial::PracticeTrial(const FeedforwardProfile &start)
    : start_(start), sum_(start.progress.size(), Eigen::Vector2d::Zero()), weight_(start.progress.size(), 0.0)
{}

void PracticeTrial::observe(double g, const Eigen::Vector2d &F_fb_N)
{
    if (start_.progress.size() < 2) return;
    size_t j;
    double w;
    bracket(start_.progress, g, j, w);
    sum_[j] += (1.0 - w) * F_fb_N;
    weight_[j] += 1.0 - w;
    sum_[j + 1] += w * F_fb_N;
    weight_[j + 1] += w;
}

FeedforwardProfile PracticeTrial::learned(double retention, double rate, double spread) const
{
    FeedforwardProfile p = start_;
    const size_t n = p.progress.size();
    for (size_t j = 0; j < n; ++j) {
        Eigen::Vector2d sum = Eigen::Vector2d::Zero();
        double weight = 0.0;
        for (size_t i = 0; i < n; ++i) {
            const double u = spread > 0.0 ? (p.progress[i] - p.progress[j]) / spread
                                          : (i == j ? 0.0 : std::numeric_limits<double>::infinity());
            const double k = std::exp(-0.5 * u * u);
            sum += k * sum_[i];
            weight += k * weight_[i];
        }
        if (weight > 1e-9) p.F_N[j] = retention * p.F_N[j] + rate * sum / weight;
    }
    return p;
}

}  // namespace varimp
