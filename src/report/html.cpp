#include "pamctl/report/html.hpp"

#include <md4c-html.h>

#include <cctype>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace pamctl {

namespace {

std::string base64(const std::string& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) | (static_cast<unsigned char>(in[i + 1]) << 8) |
                       static_cast<unsigned char>(in[i + 2]);
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += t[(v >> 6) & 63];
    out += t[v & 63];
  }
  if (i < in.size()) {
    unsigned v = static_cast<unsigned char>(in[i]) << 16;
    if (i + 1 < in.size()) v |= static_cast<unsigned char>(in[i + 1]) << 8;
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += i + 1 < in.size() ? t[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '&')
      o += "&amp;";
    else if (c == '"')
      o += "&quot;";
    else
      o += c;
  }
  return o;
}

/// md4c-html writes an image source URL-escaped (%XX) inside an HTML attribute (&amp;): undo both.
std::string image_path(const std::string& src) {
  std::string a;
  for (std::size_t i = 0; i < src.size(); ++i) {
    if (src.compare(i, 5, "&amp;") == 0) {
      a += '&';
      i += 4;
    } else if (src[i] == '%' && i + 2 < src.size() && std::isxdigit(static_cast<unsigned char>(src[i + 1])) &&
               std::isxdigit(static_cast<unsigned char>(src[i + 2]))) {
      a += static_cast<char>(std::stoi(src.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      a += src[i];
    }
  }
  return a;
}

std::string mime_type(const std::filesystem::path& p) {
  const std::string ext = p.extension().string();
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".jpg" || ext == ".jpeg") return "image/jpeg";
  if (ext == ".gif") return "image/gif";
  return "image/png";
}

/// Replaces every relative `<img src="...">` by the file's bytes as a data URI.
std::string embed_images(const std::string& html, const std::filesystem::path& base) {
  static const std::string tag = "<img src=\"";
  std::string out;
  out.reserve(html.size());
  std::size_t pos = 0;
  for (std::size_t at = html.find(tag); at != std::string::npos; at = html.find(tag, pos)) {
    const std::size_t begin = at + tag.size(), end = html.find('"', begin);
    if (end == std::string::npos) break;
    out.append(html, pos, begin - pos);
    const std::string src = image_path(html.substr(begin, end - begin));
    if (src.rfind("data:", 0) == 0 || src.find("://") != std::string::npos) {
      out += html.substr(begin, end - begin);
    } else {
      const std::filesystem::path file = base / src;
      std::ifstream f(file, std::ios::binary);
      std::stringstream bytes;
      bytes << f.rdbuf();
      if (!f) throw std::runtime_error("report: cannot read the image " + file.string());
      out += "data:" + mime_type(file) + ";base64," + base64(bytes.str());
    }
    pos = end;
  }
  out.append(html, pos, std::string::npos);
  return out;
}

}  // namespace

std::string markdown_to_html(const std::string& markdown, const std::filesystem::path& base, const std::string& title) {
  std::string body;
  const int rc = md_html(
      markdown.data(), static_cast<MD_SIZE>(markdown.size()),
      [](const MD_CHAR* text, MD_SIZE size, void* user) { static_cast<std::string*>(user)->append(text, size); }, &body,
      MD_FLAG_TABLES | MD_FLAG_NOHTML, 0);
  if (rc != 0) throw std::runtime_error("report: md4c could not render the markdown");
  return "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" + html_escape(title) +
         "</title><style>"
         "body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}table{border-collapse:collapse;"
         "font-size:0.85em}td,th{border:1px solid #bbb;padding:2px 6px;vertical-align:top}th{background:#eee}"
         "img{max-width:100%}p:has(>img){margin-bottom:0.2em}em{color:#333}"
         "pre{background:#f6f6f6;padding:8px;overflow-x:auto;font-size:0.8em}</style></head><body>\n" +
         embed_images(body, base) + "</body></html>\n";
}

}  // namespace pamctl
