// A byte archive for the state of an analysis that a checkpoint must carry (the meso
// recorder's trackers and histories): one visit function per type serves both directions, so
// that what is saved and what is loaded cannot drift apart. Not a file format: only the
// binary that wrote it reads it back (checkpoints are exact only with the same binary anyway).
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <deque>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <unordered_map>
#include <utility>
#include <vector>

namespace mesogran::io {

template <class T, class = void> struct has_serialize : std::false_type {};

class Archive;
template <class T>
struct has_serialize<T,
                     std::void_t<decltype(std::declval<T&>().serialize(std::declval<Archive&>()))>>
    : std::true_type {};

class Archive {
public:
  // A writer (empty) or a reader of bytes.
  Archive() = default;
  explicit Archive(std::string bytes) : bytes_(std::move(bytes)), reading_(true) {}
  bool reading() const { return reading_; }
  const std::string& bytes() const { return bytes_; }
  // True once a reader has consumed every byte.
  bool at_end() const { return pos_ == bytes_.size(); }

  template <class T> Archive& operator()(T& v) {
    if constexpr (std::is_arithmetic_v<T> || std::is_enum_v<T>) {
      raw(&v, sizeof v);
    } else if constexpr (std::is_same_v<T, std::string>) {
      std::uint64_t n = v.size();
      raw(&n, sizeof n);
      if (reading_) v.resize(checked(n));
      raw(v.data(), v.size());
    } else if constexpr (has_serialize<T>::value) {
      v.serialize(*this);
    } else {
      visit(*this, v); // found by argument-dependent lookup, or below
    }
    return *this;
  }
  template <class T, class... R> Archive& operator()(T& v, R&... rest) {
    (*this)(v);
    return (*this)(rest...);
  }

  // Sequences, maps and fixed-size Eigen values.
  template <class T> void seq(std::vector<T>& v) {
    std::uint64_t n = v.size();
    raw(&n, sizeof n);
    if (reading_) {
      v.clear();
      v.resize(checked(n)); // every element is read next
    }
    if constexpr (std::is_arithmetic_v<T>)
      raw(v.data(), v.size() * sizeof(T));
    else
      for (auto& x : v)
        (*this)(x);
  }

  void raw(void* p, std::size_t n) {
    if (n == 0) return;
    if (reading_) {
      if (pos_ + n > bytes_.size()) throw std::runtime_error("archive: truncated state");
      std::memcpy(p, bytes_.data() + pos_, n);
      pos_ += n;
    } else {
      bytes_.append(static_cast<const char*>(p), n);
    }
  }

private:
  std::size_t checked(std::uint64_t n) const {
    if (n > bytes_.size()) throw std::runtime_error("archive: corrupt length");
    return static_cast<std::size_t>(n);
  }
  std::string bytes_;
  std::size_t pos_ = 0;
  bool reading_ = false;
};

template <class T> void visit(Archive& a, std::vector<T>& v) {
  a.seq(v);
}
template <class T> void visit(Archive& a, std::deque<T>& v) {
  std::vector<T> tmp(v.begin(), v.end());
  a.seq(tmp);
  if (a.reading()) v.assign(tmp.begin(), tmp.end());
}
template <class T, std::size_t N> void visit(Archive& a, std::array<T, N>& v) {
  for (auto& x : v)
    a(x);
}
template <class A, class B> void visit(Archive& a, std::pair<A, B>& v) {
  a(v.first, v.second);
}
template <class T> void visit(Archive& a, std::shared_ptr<T>& p) {
  if (a.reading()) p = std::make_shared<T>();
  a(*p);
}
template <class K, class V> void visit(Archive& a, std::unordered_map<K, V>& m) {
  // Saved in key order: the same state gives the same bytes.
  std::vector<std::pair<K, V>> items(m.begin(), m.end());
  std::sort(items.begin(), items.end(),
            [](const auto& x, const auto& y) { return x.first < y.first; });
  a.seq(items);
  if (a.reading()) m = std::unordered_map<K, V>(items.begin(), items.end());
}
template <class S, int R, int C> void visit(Archive& a, Eigen::Matrix<S, R, C>& m) {
  static_assert(R > 0 && C > 0, "fixed-size Eigen values only");
  a.raw(m.data(), sizeof(S) * R * C);
}

} // namespace mesogran::io
