#pragma once
/// @file html.hpp
/// The reports' HTML: markdown (CommonMark with GitHub tables) rendered by md4c.

#include <filesystem>
#include <string>

namespace pamctl {

/// A self-contained HTML page from markdown: md4c renders the body (MD_FLAG_TABLES; raw HTML
/// in the markdown is shown as text), and every image with a relative source is read from
/// `base` and embedded as a data URI (PNG, SVG, JPEG, GIF). Throws std::runtime_error when
/// md4c fails or an image cannot be read. `title` is escaped.
std::string markdown_to_html(const std::string& markdown, const std::filesystem::path& base, const std::string& title);

}  // namespace pamctl
