"""Tools that measure the lab from outside, as a browser does: a viewer client of
viser's protocol, traffic, the soak, the lab bench and the README's screenshot. Above
letitroll.app; imported only by ``letitroll bench --lab/--soak``, tests and make."""
