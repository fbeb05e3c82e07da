name: "unterminated
description: x
