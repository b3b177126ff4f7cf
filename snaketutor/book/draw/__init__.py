"""Matplotlib drawings that several chapters share: the robot (:mod:`~snaketutor.book.draw.robot`),
paths, the potential and the guidance field (:mod:`~snaketutor.book.draw.fields`), labelled
sketches (:mod:`~snaketutor.book.draw.sketches`).
"""
