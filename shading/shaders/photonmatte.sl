/* photonmatte.sl - a matte surface that shows a photon map directly (book §4.3.3.2,
 * Figure 4.11 a): Cs times the irradiance the map estimates from its nearest "estimator"
 * photons, with no light shaders and no final gathering. For looking at what a photon pass
 * made: the global map is splotchy this way (which is why final gathering reads it only at
 * its rays' hits), the caustic map is what caustic() adds. "map" empty: the surface's
 * Attribute "photon" "globalmap" ("caustic" 1: its "causticmap").
 */

surface
photonmatte(
    string map = "";
    float estimator = 100;
    float caustic = 0)
{
    normal Nf = faceforward(normalize(N), I);
    string file = map;
    if (file == "") {
        string named = "";
        if (caustic != 0) attribute("photon:causticmap", named);
        else attribute("photon:globalmap", named);
        file = named;
    }
    Oi = Os;
    Ci = Os * Cs * photonmap(file, P, Nf, "estimator", estimator);
}
